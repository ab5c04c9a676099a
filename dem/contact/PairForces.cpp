// See PairForces.hpp.
#include "dem/parallel/Parallel.hpp"
#include "dem/contact/PairForces.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>

#include "dem/contact/CapsuleKernel.hpp"
#include "dem/contact/PairLanes.hpp"
#include "dem/contact/SphereKernel.hpp"

namespace needle::dem {

double parallelBlend(double sin_angle) {
  constexpr double s1 = 0.034899496702500969, s2 = 0.10452846326765347;  // sin 2°, sin 6°
  const double t = std::clamp((s2 - sin_angle) / (s2 - s1), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

namespace {

template <bool kF, bool kD, bool kDirect>
std::size_t run(const PairKernel& K, Particles& p, NeighborList& nl, const LawView& law, double dt, double* sums,
                double* segment_sums, PairOwners* owners, const PackedLines& packed, KernelPart part) {
  if (K.spheres)
    return packed.geometry ? sphereKernel<kF, kD, kDirect, true>(p, nl, law, dt, sums, owners, packed, part)
                           : sphereKernel<kF, kD, kDirect, false>(p, nl, law, dt, sums, owners, packed, part);
  if (K.record) {
    if (!nl.hasOffsets()) throw std::logic_error("recording contacts needs a neighbour list with overlap offsets (breakage)");
    return capsuleKernel<kF, kD, kDirect, true>(nl, law, dt, sums, K.segments->data(), segment_sums, owners, packed, part);
  }
  return capsuleKernel<kF, kD, kDirect, false>(nl, law, dt, sums, nullptr, nullptr, owners, packed, part);
}

template <bool kDirect>
std::size_t runFlags(const PairKernel& K, Particles& p, NeighborList& nl, const LawView& law, double dt, double* sums,
                     double* segment_sums, PairOwners* owners, const PackedLines& packed, KernelPart part = {}) {
  if (K.friction)
    return K.damping ? run<true, true, kDirect>(K, p, nl, law, dt, sums, segment_sums, owners, packed, part)
                     : run<true, false, kDirect>(K, p, nl, law, dt, sums, segment_sums, owners, packed, part);
  return K.damping ? run<false, true, kDirect>(K, p, nl, law, dt, sums, segment_sums, owners, packed, part)
                   : run<false, false, kDirect>(K, p, nl, law, dt, sums, segment_sums, owners, packed, part);
}

// A particle's share of a step's work, for ThreadRanges: its own loops, and the pairs it is
// first of (their range's), each a touch test and, touching, the contact law. The weights are
// the one-thread profile of the settled 8,000-sphere bed (per particle 1.1, per listed pair 0.5,
// per touching pair 1.0, in perf samples; taken as 1, 0.5 and 1). Rods are weighted alike,
// unmeasured: their pairs cost more, but so does all of their step.
std::vector<double> pairWork(const NeighborList& nl, std::size_t particles) {
  std::vector<double> work(particles, 1.0);
  for (std::size_t k = 0; k < nl.pairs(); ++k) work[nl.first_[k]] += nl.history().touching[k] ? 1.5 : 0.5;
  return work;
}

}  // namespace

void PairKernel::addContact(const Particles& p, std::uint32_t i, const Vec3& point, const Vec3& force) const {
  if (segment_sums_.size() != kSegmentSums * p.size()) return;
  (*segments)[i].addAt(&segment_sums_[kSegmentSums * i], p.position(i), p.axis(i), point, force);
}

// Calls between looks at the threads' shares (ThreadShares), so that the ranges follow the
// threads' speeds while the neighbour list is kept (a settled bed keeps it for thousands of steps).
constexpr int kRetuneCalls = 200;
// Calls between the ones whose ranges are timed: a thread's CPU clock is a system call (costly
// on a virtual machine), two per thread and call, and timing every call was a measurable share
// of a small bed's step on two threads (bench/results/HISTORY.md, "Numbers behind the source
// comments"). Each retune still sees kRetuneCalls / kTimedEvery calls.
constexpr int kTimedEvery = 8;

// Everything before the parallel parts, on one thread: the recording sums, the law's constants,
// the sums' and lines' sizes, and with several threads the incidences and the pair owners.
// True when the sums must be zeroed first (the last call kept them for breakage).
bool PairKernel::prepare(Particles& p, NeighborList& nl, const MaterialTable& mt, bool serial) const {
  const std::size_t n = p.size();
  const bool measure = measures();
  if (measure) {
    if (!segments || segments->size() != n)
      throw std::logic_error("recording contacts needs every particle's plane segments (breakage sets them)");
    segment_sums_.assign(kSegmentSums * n, 0.0);
  }
  law_.assign(mt);
  // Zeroed by the threads that add to them (ThreadRanges): zeroed on one thread, each sum's
  // cache line sat in that core and the other thread fetched it back to add (the second
  // thread's kernel ran markedly slower than the first's: bench/results/HISTORY.md). Zeroed as
  // they are added to the forces (addSums, no parallel region of their own), unless breakage
  // reads them after the step.
  bool zero = false;
  if (sums_.size() != 6 * n) sums_.assign(6 * n, 0.0);
  else zero = !sums_zero_;
  // Each particle's geometry and motion in a line each (PackedGeometry, PackedMotion), for the
  // rods' closest-point search and contact law, and the spheres' contact law (up to
  // kPackedSpheresMax spheres).
  lines_ = !spheres || n <= kPackedSpheresMax;
  if (lines_) {
    geometry_.resize(kGeometryValues * n);
    motion_.resize(kMotionValues * n);
  }
  if (measure || !serial) nl.ensureIncidences();  // breakage lists contacts through them; threads add late pairs by them
  if (!serial) {
    static_assert(kSphereBatch == kCapsuleBatch, "one range layout for both kernels");
    const int threads = omp_get_max_threads();
    const bool fresh = owners_.generation != nl.generation() || owners_.ranges() != threads || owners_.owner.size() != n;
    if (fresh || ++owners_.calls >= kRetuneCalls) {
      owners_.calls = 0;
      const bool moved = shares_.update(p.ranges.rangeWork(), threads);
      if (fresh || moved) {
        p.ranges.balance(pairWork(nl, n), threads, shares_.shares());
        owners_.assign(nl, n, kSphereBatch, threads, p.ranges);  // the same until the list is rebuilt or the shares move
        // Results kept for addLate(). Resized, not made afresh: remade every few hundred steps,
        // fresh blocks this large come from mmap and cost their page faults each time.
        const std::size_t S3 = 3 * owners_.stored;
        owners_.force.resize(S3);
        owners_.torque_first.resize(S3);
        owners_.torque_second.resize(S3);
      }
    }
    owners_.shares = owners_.calls % kTimedEvery == 0 ? &shares_ : nullptr;
  }
  return zero;
}

void PairKernel::packLines(const Particles& p, std::size_t first, std::size_t last, bool zero) const {
  if (zero) std::fill(sums_.begin() + 6 * first, sums_.begin() + 6 * last, 0.0);
  if (!lines_) return;
  PackedGeometry::of(p, first, last, geometry_.data());
  PackedMotion::of(p, first, last, motion_.data());
}

// Each thread adds its particles' late pairs, then their sums to the forces.
void PairKernel::addSums(Particles& p, const NeighborList& nl, std::size_t first, std::size_t last, bool serial) const {
  const bool keep = record;  // breakage reads the sums after the step (pairSums)
  const PlaneSegments* segs = measures() ? segments->data() : nullptr;
  double* segment_sums = segs ? segment_sums_.data() : nullptr;
  if (!serial) addLate(p, nl, owners_, sums_.data(), segs, segment_sums, first, last);
  for (std::size_t i = first; i < last; ++i) {
    double* s = &sums_[6 * i];
    p.fx[i] += s[0];
    p.fy[i] += s[1];
    p.fz[i] += s[2];
    p.tx[i] += s[3];
    p.ty[i] += s[4];
    p.tz[i] += s[5];
    if (!keep) std::fill_n(s, 6, 0.0);
  }
}

std::size_t PairKernel::apply(Particles& p, NeighborList& nl, const MaterialTable& mt, double dt) const {
  const std::size_t n = p.size();
  const bool serial = !runParallel(n) || (spheres && n < kParallelMinSpheres);
  const bool zero = prepare(p, nl, mt, serial);
  if (zero || lines_)
    forEachRange(p.ranges, n, runParallelLight(n), [&](std::size_t first, std::size_t last) { packLines(p, first, last, zero); });
  const LawView law(law_);
  const PackedLines packed{lines_ ? geometry_.data() : nullptr, lines_ ? motion_.data() : nullptr};
  double* segment_sums = measures() ? segment_sums_.data() : nullptr;
  const std::size_t touching = serial ? runFlags<true>(*this, p, nl, law, dt, sums_.data(), segment_sums, nullptr, packed)
                                      : runFlags<false>(*this, p, nl, law, dt, sums_.data(), segment_sums, &owners_, packed);
  forEachRange(p.ranges, n, !serial || runParallelLight(n),
               [&](std::size_t first, std::size_t last) { addSums(p, nl, first, last, serial); });
  sums_zero_ = !record;
  return touching;
}

bool PairKernel::teamPrepare(Particles& p, NeighborList& nl, const MaterialTable& mt) const {
  if (record) throw std::logic_error("the team step does not record contacts (breakage runs the step on its own)");
  return prepare(p, nl, mt, false);
}

void PairKernel::teamFinish(std::size_t unheld) const {
  if (unheld) throwUnheld(unheld);
  sums_zero_ = true;
}

std::size_t PairKernel::teamPairs(Particles& p, NeighborList& nl, double dt, int range, std::size_t& unheld) const {
  const LawView law(law_);
  const PackedLines packed{lines_ ? geometry_.data() : nullptr, lines_ ? motion_.data() : nullptr};
  return runFlags<false>(*this, p, nl, law, dt, sums_.data(), nullptr, &owners_, packed, KernelPart{range, &unheld});
}

}  // namespace needle::dem
