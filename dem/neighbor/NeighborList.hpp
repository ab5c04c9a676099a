// Verlet neighbour list of spherocylinder pairs: those whose capsule distance (segment distance
// − R_i − R_j) is below the skin (PairSearch). It is rebuilt when any
// segment end (translation and rotation) has moved more than half the skin since the last
// build: a point of a segment moves by an affine mix of its ends' displacements, so no pair
// outside the list can have come into contact. A pair holds only its two indices; what its
// contacts remember (springs, touching slots, birth overlaps, records) is its ContactHistory,
// carried over at a rebuild by particle id. The contact constants come from the two bodies and
// the material pair when the forces are computed.
#pragma once
#include <cstdint>
#include <vector>

#include "dem/neighbor/ContactHistory.hpp"
#include "dem/particles/Particles.hpp"

namespace needle::dem {

class NeighborList {
 public:
  // slots: contacts per pair (1 for spheres, 3 for rods); offsets: keep each slot's birth
  // overlap (breakage only).
  NeighborList(double skin, int slots, bool offsets = false) : skin_(skin), slots_(slots), history_(slots, offsets) {}

  double skin() const { return skin_; }
  // The skin of the next build (AdaptiveSkin): the list's pairs stay those of the last build.
  void setSkin(double skin) { skin_ = skin; }
  int slots() const { return slots_; }
  bool hasOffsets() const { return history_.hasOffsets(); }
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
  // A rod split in two: daughter 1 kept its index `parent`, daughter 2 was appended at
  // `daughter` (p holds both). Both daughters' capsules lie inside the parent's, so every
  // particle one of them can touch before the next build is one the parent could: the list
  // gives each daughter the parent's partners (and the pair of daughters) instead of searching
  // again, and each daughter's reference ends are the points of the parent's reference segment
  // it is made of, so movedHalfSkin stays exact. Histories are carried over as by a build (the
  // hand-over), and pairs with a daughter hold end springs (their turn bound is the daughter's).
  struct Split {
    std::uint32_t parent, daughter;
  };
  // Whether the list can take splits of these particles (a rod list built for them as they
  // were before the splits); if not, build() instead.
  bool canSplit(const Particles& p, const std::vector<Split>& splits) const;
  void split(const Particles& p, const std::vector<Split>& splits);
  // The particles were renumbered (Particles::permute with `order`: p is already in the new
  // order): the pairs, their histories and the reference ends follow, so the next build carries
  // the histories over as if nothing had moved. Pairs stay stored with the smaller index first:
  // one whose order the renumbering reversed is turned round (ContactHistory::reorder), exact
  // for its closest-point spring, and for the end springs of nearly parallel rods the same
  // approximation as breakage's hand-over (their slots lie along the second rod's axis).
  // Needs a list built for these particles (builtFor).
  void renumber(const Particles& p, const std::vector<std::uint32_t>& order);
  // Brute force over all pairs (the test oracle for build()).
  std::vector<std::pair<long long, long long>> bruteForcePairs(const Particles& p) const;

  // Pair k: the indices of its particles, first < second, the list ordered by (first, second).
  std::vector<std::uint32_t> first_, second_;
  // The contacts' memory of pair k, in the same order (see ContactHistory).
  ContactHistory& history() { return history_; }
  const ContactHistory& history() const { return history_; }
  // For particle k, the pairs it belongs to: incidence_[start_[k] .. start_[k+1]) = 2·pair + (second ? 1 : 0),
  // in pair order. Made on demand (ensureIncidences: several threads, or the contact records of
  // breakage), so a serial run without breakage holds none.
  std::vector<std::uint32_t> start_, incidence_;
  void ensureIncidences();

  // Bytes the list holds: pairs with their contact histories, per-particle ranges, build state.
  std::size_t bytes() const;

  // The whole list state, so that a restarted run continues bit for bit.
  void save(ArchiveWriter& a) const;
  void load(ArchiveReader& a, const Particles& p);

 private:
  // The spring layout of the new pairs: which rod pairs can come near parallel (end slots).
  std::vector<std::uint32_t> endSlots(const Particles& p) const;
  // Both segment ends of each particle now (a sphere: its centre), for movedHalfSkin.
  void recordEnds(const Particles& p);
  // split(): the daughters' reference ends, cut from the parent's.
  void splitEnds(const Particles& p, const Split& s);
  bool withinSkin(const Particles& p, std::size_t i, std::size_t j) const;
  // Per particle: how far (rad) its axis can turn before the next build, while no segment end
  // moves by more than half the skin (infinity for a sphere, which has no end contacts).
  std::vector<double> turnBounds(const Particles& p) const;
  // From the pairs: the particle ids they were formed between (and a new generation).
  void derive(const Particles& p);
  double skin_;
  int slots_;
  ContactHistory history_;
  long long builds_ = 0;
  long built_at_ = 0;
  std::size_t apart_ = 0;
  std::uint64_t generation_ = 0;
  std::uint64_t incidence_generation_ = 0;  // the pairs start_ and incidence_ were made for (0: none)
  std::vector<double> ends_;  // N × 6: both segment ends at the last build (spheres: N × 3, the centre)
  std::size_t endStride() const { return slots_ == 1 ? 3 : 6; }
  std::vector<long long> ids_;  // N: each particle's id when the pairs were formed (a rebuild matches histories by them)
  static constexpr std::uint32_t kNoSplit = 0xffffffffu;
};

}  // namespace needle::dem
