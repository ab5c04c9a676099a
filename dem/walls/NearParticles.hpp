// The particles that can touch an analytic wall before the next neighbour-list build, so that
// the wall loop visits those instead of every particle (a box bed's six planes each scanning
// every particle were a large share of a settled bed's step: bench/results/HISTORY.md).
// Why it is safe: the neighbour list is rebuilt before any segment end has moved half a skin
// since its last build, and a capsule's gap to a plane or a cylinder changes by no more than its
// ends move. So a particle whose gap was at least `reach` at the build cannot touch until the
// next build, unless the wall itself has travelled reach − skin/2: then the wall scans every
// particle again until the next build. The reach may exceed the skin, so that a moving wall
// (a lid, a blade) outlasts the lists of a small adaptive skin (AdaptiveSkin).
#pragma once
#include <algorithm>
#include <cstdint>
#include <vector>

#include "dem/math/Capacity.hpp"
#include "dem/walls/BlockReduction.hpp"

namespace needle::dem {

class NearParticles {
 public:
  // At a neighbour build: keeps the particles with gap(i) < reach, in index order, grouped by
  // reduction block (the wall loops sum block by block, in the same order either way), for as
  // long as no particle moves more than `travel` (reach > travel).
  template <class Gap>
  void refresh(std::size_t particles, double reach, double travel, Gap gap) {
    const std::size_t blocks = (particles + kReductionBlock - 1) / kReductionBlock;
    near_.clear();
    block_start_.assign(blocks + 1, 0);
    for (std::size_t b = 0; b < blocks; ++b) {
      for (std::size_t i = b * kReductionBlock; i < std::min(particles, (b + 1) * kReductionBlock); ++i)
        if (gap(i) < reach) near_.push_back(static_cast<std::uint32_t>(i));
      block_start_[b + 1] = static_cast<std::uint32_t>(near_.size());
    }
    allowance_ = reach - travel;
    valid_ = true;
  }
  // The wall moved by `distance` (any direction): past reach − travel the list may miss a particle.
  void wallMoved(double distance) {
    allowance_ -= distance;
    if (allowance_ < 0) valid_ = false;
  }
  // Particle `parent` split and its daughter 2 was appended at `daughter` (the largest index,
  // of `particles`): the daughter is near where the parent was, since its capsule lies inside
  // the parent's and its reference ends are the parent's points (NeighborList::split).
  void addDaughter(std::size_t parent, std::size_t daughter, std::size_t particles) {
    if (!valid_) return;
    const std::size_t blocks = (particles + kReductionBlock - 1) / kReductionBlock;
    if (block_start_.size() < blocks + 1) block_start_.resize(blocks + 1, static_cast<std::uint32_t>(near_.size()));
    if (!std::binary_search(near_.begin(), near_.end(), static_cast<std::uint32_t>(parent))) return;
    near_.push_back(static_cast<std::uint32_t>(daughter));
    for (std::size_t b = daughter / kReductionBlock + 1; b <= blocks; ++b) block_start_[b] = static_cast<std::uint32_t>(near_.size());
  }
  // Particles changed outside a build: scan all until the next build (a loaded state refreshes
  // the list at once: Runner).
  void invalidate() { valid_ = false; }
  bool valid() const { return valid_; }
  // All near particles, in index order (whatever valid() says).
  const std::vector<std::uint32_t>& all() const { return near_; }
  // Block b's near particles, while valid().
  const std::uint32_t* begin(std::size_t b) const { return near_.data() + block_start_[b]; }
  const std::uint32_t* end(std::size_t b) const { return near_.data() + block_start_[b + 1]; }
  std::size_t bytes() const { return capacityBytes(near_, block_start_); }

 private:
  std::vector<std::uint32_t> near_, block_start_;
  double allowance_ = 0;
  bool valid_ = false;
};

}  // namespace needle::dem
