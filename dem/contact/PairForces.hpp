// Particle–particle contact forces over the neighbour list, each particle's pairs summed in
// list order whatever the number of threads (PairOwners), so the results are bit-identical for
// any number of threads.
#pragma once
#include <cstdint>
#include <vector>

#include "dem/contact/PlaneSegments.hpp"
#include "dem/contact/HertzMindlin.hpp"
#include "dem/contact/Materials.hpp"
#include "dem/math/CacheAligned.hpp"
#include "dem/math/Capacity.hpp"
#include "dem/neighbor/NeighborList.hpp"
#include "dem/parallel/ThreadRanges.hpp"
#include "dem/parallel/ThreadShares.hpp"

namespace needle::dem {

// Several threads: the pairs go to them in contiguous ranges of whole batches (range t is
// pairs [start[t], start[t+1])). A particle's owner is the range of its first pair. Its pairs in
// that range come first in pair order, so they are added to its total as they are computed;
// those in later ranges (the particles near a range boundary) are stored per pair and added
// after, in pair order. Every particle's sum is thus formed in pair order whatever the number of
// threads: the order of one thread, which adds every pair as it goes. Only the pairs with a side
// their range does not own keep their results, in `force` and the torques at their
// `place` (how many they are depends on how far apart in index the particles of a pair are:
// about half the pairs of a bed poured in random order, few where the order follows space).
struct PairOwners {
  std::vector<std::size_t> start;    // ranges + 1
  std::vector<std::int32_t> owner;   // per particle: its first pair's range (−1: no pairs)
  std::vector<std::uint32_t> late;   // particles with pairs beyond their owner's range
  std::vector<std::uint32_t> place;  // per pair: where it keeps its results (kNone: both sides owned)
  std::size_t stored = 0;            // pairs that keep their results
  std::vector<double> force, torque_first, torque_second;  // stored × 3: those results, this step's
  std::uint64_t generation = 0;      // the neighbour list's pairs they were assigned for (0: none)
  int calls = 0;                     // since they were assigned
  ThreadShares* shares = nullptr;    // where the kernels time their ranges (for the next balance)
  static constexpr std::uint32_t kNone = 0xffffffffu;
  int ranges() const { return static_cast<int>(start.size()) - 1; }
  void assign(const NeighborList& nl, std::size_t particles, std::size_t batch, int threads, const ThreadRanges& ranges);
};

// Each particle's centre, axis, core half-length and radius in one cache line (8 doubles, in
// that order), for the rod kernel's closest-point search and the contact laws (rods', and
// spheres' up to kPackedSpheresMax): a batch then loads a particle's geometry with one load and
// turns 8 pairs' lines into columns with a transpose, where eight gathers (one per column of
// Particles) had been most of the search's time. The values are copies, so the
// results are the same bit for bit.
inline constexpr std::size_t kGeometryValues = 8;
struct PackedGeometry {
  static void of(const Particles& p, std::size_t first, std::size_t last, double* out) {
    for (std::size_t i = first; i < last; ++i) {
      double* g = out + kGeometryValues * i;
      g[0] = p.x[i], g[1] = p.y[i], g[2] = p.z[i], g[3] = p.ax[i], g[4] = p.ay[i], g[5] = p.az[i], g[6] = p.half[i], g[7] = p.radius[i];
    }
  }
};

// Each particle's velocity, angular velocity, mass and material (as a double: a small integer,
// exact) in one cache line, for the contact laws, loaded as PackedGeometry is.
inline constexpr std::size_t kMotionValues = 8;
struct PackedMotion {
  static void of(const Particles& p, std::size_t first, std::size_t last, double* out) {
    for (std::size_t i = first; i < last; ++i) {
      double* v = out + kMotionValues * i;
      v[0] = p.vx[i], v[1] = p.vy[i], v[2] = p.vz[i], v[3] = p.wx[i], v[4] = p.wy[i], v[5] = p.wz[i], v[6] = p.mass[i];
      v[7] = static_cast<double>(p.material[i]);
    }
  }
};

// Which kernel a scene needs, chosen once: spheres only (one contact, no segment algebra) or
// spherocylinders; friction and damping on or off (template flags, no branch per pair).
struct PairKernel {
  bool spheres = true, friction = true, damping = true;
  // Record every contact's point and force per pair and slot (ContactHistory::records), for the
  // internal loads of breakage, and sum them per particle by the segments of its planes
  // (`segments`, one per particle, set by breakage) for its first stress bound (segmentSums);
  // off (and so free) unless breakage is on.
  bool record = false;
  const AlignedVector<PlaneSegments>* segments = nullptr;
  // Computes the pair forces and adds each particle's sum to p.f and p.t; returns the number
  // of touching pairs. With one thread the sums are formed as the pairs are visited; with more,
  // as well, except the pairs of particles near a thread's range boundary, which are stored and
  // added afterwards (PairOwners): the same order either way, so the results are bit-identical
  // for any number of threads.
  std::size_t apply(Particles& p, NeighborList& nl, const MaterialTable& mt, double dt) const;

  // apply() in parts, for the threads of a parallel region that the caller holds for the whole
  // step (Simulation's team step), always in the several-thread layout; not while recording.
  // On one thread before the region: teamPrepare (true: the sums are to be zeroed, by
  // teamPack). Then on every thread for its particles (ThreadRanges), a barrier, its pair range
  // (teamPairs: touching pairs; end contacts without a spring are counted into `unheld`, an
  // error for the caller to raise), a barrier, and its particles' sums added to the forces
  // (teamSums). On one thread after: teamFinish, given the threads' `unheld` summed (it throws
  // as apply() would). The same operations as apply(): the same bits.
  bool teamPrepare(Particles& p, NeighborList& nl, const MaterialTable& mt) const;
  void teamPack(const Particles& p, std::size_t first, std::size_t last, bool zero) const { packLines(p, first, last, zero); }
  std::size_t teamPairs(Particles& p, NeighborList& nl, double dt, int range, std::size_t& unheld) const;
  void teamSums(Particles& p, const NeighborList& nl, std::size_t first, std::size_t last) const { addSums(p, nl, first, last, false); }
  void teamFinish(std::size_t unheld) const;

  // From the last apply() with `record` on: each particle's pair force and torque about its
  // centre (particles × 6). Without `record` they are zeroed as they are added to the forces.
  const std::vector<double>& pairSums() const { return sums_; }
  // With `record`, from the last apply (capsule kernel): per particle its contacts summed by
  // segment (particles × kSegmentSums, as PlaneSegments::add): its pairs, and the contacts
  // given to addContact (the walls').
  const AlignedVector<double>& segmentSums() const { return segment_sums_; }
  // A contact of particle i the kernel did not compute (a wall's), at `point` with `force` on
  // it, added to its segment sums; for the force computation that recorded (Simulation calls it
  // only then), nothing if no apply has summed them yet.
  void addContact(const Particles& p, std::uint32_t i, const Vec3& point, const Vec3& force) const;
  // Bytes its scratch holds: the pair sums, the segment sums of recording, the packed geometry
  // and motion, the owners of several threads.
  std::size_t bytes() const {
    return capacityBytes(sums_, segment_sums_, geometry_, motion_, owners_.start, owners_.owner, owners_.late, owners_.place,
                         owners_.force, owners_.torque_first, owners_.torque_second);
  }

 private:
  bool measures() const { return record && !spheres; }  // rods' contacts summed by plane segment
  bool prepare(Particles& p, NeighborList& nl, const MaterialTable& mt, bool serial) const;
  void packLines(const Particles& p, std::size_t first, std::size_t last, bool zero) const;
  void addSums(Particles& p, const NeighborList& nl, std::size_t first, std::size_t last, bool serial) const;
  mutable bool lines_ = false;         // the packed lines are made (prepare)
  mutable std::vector<double> sums_;   // particles × 6: each particle's pair force and torque
  mutable bool sums_zero_ = false;      // zeroed by the last apply, once added
  mutable AlignedVector<double> segment_sums_;  // particles × kSegmentSums (recording only)
  mutable AlignedVector<double> geometry_;      // particles × kGeometryValues (PackedGeometry)
  mutable AlignedVector<double> motion_;        // particles × kMotionValues (PackedMotion)
  mutable PairOwners owners_;           // several threads: who adds which pair
  mutable ThreadShares shares_;         // several threads: how much of the work each takes
  mutable LawColumns law_;              // the material pairs' constants, refreshed each apply (a few entries)
};

// The blend between the single closest-point contact and the two end contacts of nearly
// parallel rods: 1 below 2°, 0 above 6°, smooth between (exposed for the continuity test).
double parallelBlend(double sin_angle);

}  // namespace needle::dem
