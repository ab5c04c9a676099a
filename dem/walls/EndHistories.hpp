// The contact history an analytic wall keeps per particle: a tangential spring and a birth
// overlap at each end of the core segment (end 0 = centre + h·axis, end 1 = centre − h·axis).
// Sparse: only particles touching the wall hold an entry (64 B), and, for a plane wall, every
// particle in its near list until the next neighbour build; the rest cost a 4-byte index.
// Entries live in one pool per block of `kBlock` consecutive particles, so the wall loops,
// which hand whole blocks to threads, create and free entries without sharing anything.
#pragma once
#include <algorithm>
#include <cstdint>
#include <limits>
#include <vector>

#include "dem/math/Capacity.hpp"
#include "dem/walls/BlockReduction.hpp"

namespace needle::dem {

class EndHistories {
 public:
  static constexpr std::size_t kBlock = kReductionBlock;  // the blocks the wall loops give to threads
  struct Entry {
    double xi[6] = {0, 0, 0, 0, 0, 0};  // 2 ends × 3: tangential springs
    double offset[2] = {0, 0};          // overlap each end was born with
  };

  void resize(std::size_t particles) {
    slot_.resize(particles, kNone);
    const std::size_t blocks = (particles + kBlock - 1) / kBlock;
    if (pools_.size() < blocks) {
      pools_.resize(blocks);
      free_.resize(blocks);
    }
  }
  bool has(std::size_t i) const { return slot_[i] != kNone; }
  // Particle i's entry, created zeroed if it has none.
  Entry& at(std::size_t i) {
    const std::size_t b = i / kBlock;
    if (slot_[i] == kNone) {
      if (free_[b].empty()) {
        slot_[i] = static_cast<std::uint32_t>(pools_[b].size());
        pools_[b].emplace_back();
      } else {
        slot_[i] = free_[b].back();
        free_[b].pop_back();
        pools_[b][slot_[i]] = Entry{};
      }
    }
    return pools_[b][slot_[i]];
  }
  // For a loop that reads and writes a block's entries in place (PlaneContacts): particle i's
  // entry is pool(i / kBlock)[slot(i)], valid while no entry of the block is made or freed.
  const std::uint32_t* slots() const { return slot_.data(); }
  Entry* pool(std::size_t block) { return pools_[block].data(); }
  // Whether particle i's entry holds nothing (zero springs and overlaps; true without one).
  bool empty(std::size_t i) const {
    if (slot_[i] == kNone) return true;
    const Entry& e = pools_[i / kBlock][slot_[i]];
    return std::all_of(e.xi, e.xi + 6, [](double v) { return v == 0.0; }) && e.offset[0] == 0.0 && e.offset[1] == 0.0;
  }
  // Forgets particle i's history (it touches the wall no more).
  void clear(std::size_t i) {
    if (slot_[i] == kNone) return;
    free_[i / kBlock].push_back(slot_[i]);
    slot_[i] = kNone;
  }
  // After a split: the daughter at `parent` keeps end 1, the new one at `daughter` takes end 0;
  // each one's other end is its new cap, which starts force-free at the overlap it was born
  // with (parent_cap, daughter_cap: the wall's overlap of those ends, negative if apart).
  void split(std::size_t parent, std::size_t daughter, double parent_cap, double daughter_cap) {
    const Entry old = has(parent) ? pools_[parent / kBlock][slot_[parent]] : Entry{};
    Entry& d = at(daughter);
    std::copy_n(old.xi, 3, d.xi);
    d.offset[0] = old.offset[0];
    std::fill_n(d.xi + 3, 3, 0.0);
    d.offset[1] = std::max(0.0, daughter_cap);
    Entry& q = at(parent);
    std::fill_n(q.xi, 3, 0.0);
    q.offset[0] = std::max(0.0, parent_cap);
  }
  // Particle i takes the entry of particle order[i] (Wall::permute).
  void permute(const std::vector<std::uint32_t>& order) {
    EndHistories moved;
    moved.resize(order.size());
    for (std::size_t i = 0; i < order.size(); ++i)
      if (has(order[i])) moved.at(i) = pools_[order[i] / kBlock][slot_[order[i]]];
    *this = std::move(moved);
  }
  std::size_t bytes() const {
    std::size_t b = capacityBytes(slot_) + pools_.capacity() * sizeof(pools_[0]) + free_.capacity() * sizeof(free_[0]);
    for (const auto& p : pools_) b += p.capacity() * sizeof(Entry);
    for (const auto& f : free_) b += f.capacity() * sizeof(std::uint32_t);
    return b;
  }
  // The checkpoint holds every particle's histories densely (particles × 6 springs, then × 2
  // offsets), so it does not depend on where the entries lie.
  void save(std::vector<double>& out) const {
    const std::size_t n = slot_.size();
    out.push_back(static_cast<double>(6 * n));
    for (std::size_t i = 0; i < n; ++i)
      for (int k = 0; k < 6; ++k) out.push_back(has(i) ? pools_[i / kBlock][slot_[i]].xi[k] : 0.0);
    for (std::size_t i = 0; i < n; ++i)
      for (int k = 0; k < 2; ++k) out.push_back(has(i) ? pools_[i / kBlock][slot_[i]].offset[k] : 0.0);
  }
  void load(const double*& in) {
    const auto n = static_cast<std::size_t>(*in++) / 6;
    slot_.assign(n, kNone);
    pools_.clear();
    free_.clear();
    resize(n);
    const double* xi = in;
    const double* off = in + 6 * n;
    for (std::size_t i = 0; i < n; ++i) {
      const bool any = std::any_of(xi + 6 * i, xi + 6 * i + 6, [](double v) { return v != 0.0; }) ||
                       off[2 * i] != 0.0 || off[2 * i + 1] != 0.0;
      if (!any) continue;
      Entry& e = at(i);
      std::copy_n(xi + 6 * i, 6, e.xi);
      std::copy_n(off + 2 * i, 2, e.offset);
    }
    in += 8 * n;
  }

 private:
  static constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> slot_;                // particles: entry in its block's pool, or kNone
  std::vector<std::vector<Entry>> pools_;          // per block of kBlock particles
  std::vector<std::vector<std::uint32_t>> free_;   // per block: entries to reuse
};

}  // namespace needle::dem
