// Verlet neighbour list of spherocylinder pairs: bins on the centres, each candidate kept when
// the capsule distance (segment distance − R_i − R_j) is below the skin. It is rebuilt when any
// segment end (translation and rotation) has moved more than half the skin since the last
// build: a point of a segment moves by an affine mix of its ends' displacements, so no pair
// outside the list can have come into contact. Tangential histories live per pair and slot
// and are handed over at a rebuild by particle id. A pair holds only its two indices, its
// springs and which slots touch (plus the birth overlaps where breakage is on): the contact
// constants come from the two bodies and the material pair when the forces are computed.
#pragma once
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "dem/particles/Particles.hpp"

namespace needle::dem {

class NeighborList {
 public:
  // offsets: keep each slot's birth overlap (breakage only: without it they are all zero).
  NeighborList(double skin, int slots, bool offsets = false) : skin_(skin), slots_(slots), offsets_(offsets) {}

  double skin() const { return skin_; }
  // The skin of the next build (AdaptiveSkin): the list's pairs stay those of the last build.
  void setSkin(double skin) { skin_ = skin; }
  int slots() const { return slots_; }
  bool hasOffsets() const { return offsets_; }
  // Whether a slot may hold a birth overlap, per block of kOffsetBlock consecutive pairs (the
  // rod kernel's batch): false only while every offset_ of the block is zero. Set by a build or
  // load from the offsets, by breakage where it gives one (markOffsetHeld), and by the force
  // kernel that relaxes them, block by block. The kernel skips the overlaps of the blocks that
  // hold none: an overlap of zero changes nothing, so the results are the same.
  static constexpr std::size_t kOffsetBlock = 64;
  bool offsetsHeld() const;  // in any block
  bool offsetsHeldIn(std::size_t block) const { return offset_blocks_[block] != 0; }
  void setBlockOffsetsHeld(std::size_t block, bool held) { offset_blocks_[block] = offsets_ && held; }
  void markOffsetHeld(std::size_t pair) { setBlockOffsetsHeld(pair / kOffsetBlock, true); }
  // Every block at once (a test visits all overlaps at every step with it).
  void setOffsetsHeld(bool held);
  std::size_t pairs() const { return first_.size(); }
  long long builds() const { return builds_; }
  // The step the list was built at (as given to build), and how many of its pairs were apart
  // then, listed only for the skin: what AdaptiveSkin weighs.
  long builtAt() const { return built_at_; }
  std::size_t apartAtBuild() const { return apart_; }
  // Changes whenever the pairs do (a build, or a restart's load), and differs between lists:
  // what per-list caches key on.
  std::uint64_t generation() const { return generation_; }

  bool needsRebuild(const Particles& p) const;
  // The list was built for these particles (as many as at the build); if so, whether any of
  // particles first … last − 1 has moved a segment end by more than half the skin since: the
  // part of needsRebuild a thread can do for its own range while it integrates.
  bool builtFor(const Particles& p) const { return ends_.size() == endStride() * p.size(); }
  bool movedHalfSkin(const Particles& p, std::size_t first, std::size_t last) const;
  // step: the simulation's step now, for builtAt (Simulation::buildNeighbors; tests may leave it).
  void build(const Particles& p, long step = 0);
  // Brute force over all pairs (the test oracle for build()).
  std::vector<std::pair<long long, long long>> bruteForcePairs(const Particles& p) const;

  // Pair k: indices, and per slot the tangential spring (3 doubles). Slot 0 (the closest-point
  // contact) of pair k is xi_[3k ..]. Slots 1 and 2 (the end contacts of nearly parallel rods)
  // exist only for the pairs that can come within 6° of parallel before the next build
  // (see build): end_slots_[k] = e, and they are xi_[3P + 6e ..] and xi_[3P + 6e + 3 ..].
  // Most rod pairs cross at larger angles, so they hold one spring, not three.
  std::vector<std::uint32_t> first_, second_;
  std::vector<double> xi_;
  std::vector<std::uint32_t> end_slots_;  // pairs (rod lists only): kNoEnds, or the pair's place among the end springs
  static constexpr std::uint32_t kNoEnds = 0xffffffffu;
  // The spring of pair k's slot (nullptr: a slot the pair does not hold).
  const double* spring(std::size_t k, int slot) const { return springIn(xi_, end_slots_, k, slot); }
  double* spring(std::size_t k, int slot) { return springIn(xi_, end_slots_, k, slot); }
  std::vector<double> force_, torque_first_, torque_second_;  // PairOwners::stored × 3: this step's results, several threads
  std::vector<std::uint8_t> touching_;                         // pairs: bit s set while slot s touches
  std::vector<double> offset_;                                 // pairs × slots: overlap a contact was born with (hasOffsets)
  // While recording (breakage), per slot a pair holds a spring for: the contact point and the
  // force on the first particle (6 doubles), laid out as the springs at twice their index, so
  // most pairs hold one record, not three. Valid where touching_ has the slot's bit.
  std::vector<double> contacts_;
  // Whether the last force computation recorded the contacts, and pair k's record of a slot it
  // holds: its point and the force on the first particle.
  bool recorded() const { return contacts_.size() == recordsSize(); }
  const double* record(std::size_t k, int slot) const { return &contacts_[2 * static_cast<std::size_t>(spring(k, slot) - xi_.data())]; }
  // For the kernel that writes them: the size the records take, and the record of the slot
  // whose spring starts at xi_[spring].
  std::size_t recordsSize() const { return 2 * xi_.size(); }
  double* recordOf(std::size_t spring) { return &contacts_[2 * spring]; }
  // For particle k, the pairs it belongs to: incidence_[start_[k] .. start_[k+1]) = 2·pair + (second ? 1 : 0),
  // in pair order. Made on demand (ensureIncidences: several threads, or the contact records of
  // breakage), so a serial run without breakage holds none.
  std::vector<std::uint32_t> start_, incidence_;
  void ensureIncidences();

  // Bytes the list holds: pairs with their contact histories, per-particle ranges, build state.
  std::size_t bytes() const;

  // A pair key made of the two particle ids (smaller first).
  static std::uint64_t key(long long a, long long b);
  // History to give to the pair (a, b) at the next build (breakage hands a parent's contact
  // histories to the daughter that holds each contact point): springs (slots × 3 values, in
  // slot order), overlap offsets (slots; nullptr without offsets) and which slots touch.
  void handOver(long long a, long long b, const double* xi, const double* offsets, std::uint8_t touching);
  // The whole list state, so that a restarted run continues bit for bit.
  void save(ArchiveWriter& a) const;
  void load(ArchiveReader& a, const Particles& p);

 private:
  bool withinSkin(const Particles& p, std::size_t i, std::size_t j) const;
  // Per particle: how far (rad) its axis can turn before the next build, while no segment end
  // moves by more than half the skin (infinity for a sphere, which has no end contacts).
  std::vector<double> turnBounds(const Particles& p) const;
  // (apart: += the kept pairs whose capsules do not touch)
  void keepWithinSkin(const Particles& p, std::size_t i, const std::vector<std::uint32_t>& cand,
                      std::vector<std::uint32_t>& keep, std::vector<std::uint32_t>& out, std::size_t& apart) const;
  // From the pairs: the particle ids they were formed between (and a new generation).
  void derive(const Particles& p);
  // The layout of the springs (see xi_), for this list's arrays or the ones a rebuild replaces.
  template <class Springs>
  static auto springIn(Springs& xi, const std::vector<std::uint32_t>& end_slots, std::size_t k, int slot) -> decltype(&xi[0]) {
    if (slot == 0) return &xi[3 * k];
    const std::uint32_t e = end_slots.empty() ? kNoEnds : end_slots[k];
    if (e == kNoEnds) return nullptr;
    return &xi[3 * end_slots.size() + 6 * static_cast<std::size_t>(e) + 3 * (slot - 1)];
  }
  double skin_;
  int slots_;
  bool offsets_;
  std::vector<std::uint8_t> offset_blocks_;  // per block of kOffsetBlock pairs: whether it may hold an overlap
  long long builds_ = 0;
  long built_at_ = 0;
  std::size_t apart_ = 0;
  std::uint64_t generation_ = 0;
  std::uint64_t incidence_generation_ = 0;  // the pairs start_ and incidence_ were made for (0: none)
  std::vector<double> ends_;  // N × 6: both segment ends at the last build (spheres: N × 3, the centre)
  std::size_t endStride() const { return slots_ == 1 ? 3 : 6; }
  std::vector<long long> ids_;  // N: each particle's id when the pairs were formed (a rebuild matches histories by them)
  struct Handed {
    std::vector<double> xi, offset;
    std::uint8_t touching;
  };
  std::unordered_map<std::uint64_t, Handed> handover_;
  void findOffsetsHeld();  // offset_blocks_ from offset_
};

}  // namespace needle::dem
