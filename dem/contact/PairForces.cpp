// See PairForces.hpp.
#include "dem/parallel/Parallel.hpp"
#include "dem/contact/PairForces.hpp"

#include <omp.h>

// AVX-512 with what the appending of touching pairs below uses (compress: F; 8-lane masks and
// byte tests: VL, BW; 64-bit lanes: DQ). Without it, those pairs go one at a time.
#if defined(__AVX512F__) && defined(__AVX512VL__) && defined(__AVX512BW__) && defined(__AVX512DQ__)
#define NEEDLE_AVX512_APPEND 1
#include <immintrin.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "dem/contact/PlaneSegments.hpp"
#include "dem/contact/CapsuleContacts.hpp"
#include "dem/contact/HertzMindlin.hpp"
#include "dem/geometry/SegmentDistance.hpp"

namespace needle::dem {

double parallelBlend(double sin_angle) {
  constexpr double s1 = 0.034899496702500969, s2 = 0.10452846326765347;  // sin 2°, sin 6°
  const double t = std::clamp((s2 - sin_angle) / (s2 - s1), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

namespace {


// Whether a pair's three slots hold a birth overlap (an overlap is exactly zero where none is).
inline bool holdsOverlap(const double* off) { return (off[0] != 0) | (off[1] != 0) | (off[2] != 0); }

// Each particle's pair force and torque, formed from zero in pair order: particles × 6, one
// cache line per particle (adding into the particles' six force and torque columns instead
// touches six lines per particle, and the sphere pair phase was markedly slower:
// bench/results/HISTORY.md, "Numbers behind the source comments").
inline void addTo(double* sums, std::uint32_t i, double sign, const Vec3& f, const Vec3& t) {
  double* a = sums + 6 * static_cast<std::size_t>(i);
  a[0] += sign * f.x, a[1] += sign * f.y, a[2] += sign * f.z, a[3] += t.x, a[4] += t.y, a[5] += t.z;
}

// Spheres use the packed lines up to this many. On the shared bed the lines made the pair phase
// faster than gathering from the particles' columns at 2,000 and 8,000 spheres, but not at
// 32,000, where the lines (4 MB) no longer stay in the cache between their copy and the kernel
// (bench/results/HISTORY.md, "Changes kept"). 16,384 lies between, unmeasured.
constexpr std::size_t kPackedSpheresMax = 16384;

// The packed lines of every particle (PairKernel::apply makes them each call; null for spheres
// above kPackedSpheresMax).
struct PackedLines {
  const double *geometry, *motion;
};

// Where a pair's result goes: straight into per-particle sums (one thread, pairs visited in
// order; with several, the sides whose particle the range owns), or into the pair's place for
// addLate() (the other sides).
template <bool kDirect>
struct Sink {
  NeighborList& nl;
  double* sums;
  const PlaneSegments* segments = nullptr;  // per particle (recording only)
  double* segment_sums = nullptr;           // particles × kSegmentSums (recording only)
  const PairOwners* owners = nullptr;  // several threads
  std::int32_t range = 0;               // the range being computed (several threads)
  bool owns(std::uint32_t i) const {
    if constexpr (kDirect) return true;
    return owners->owner[i] == range;
  }
  // One contact slot (force f on i, moments r_i × f and r_j × f; each side's segment and
  // terms, PlaneSegments) to the segment sums of the sides this range owns; addLate() adds the
  // others from the record.
  void putContact(std::uint32_t i, std::uint32_t j, const Vec3& f, const Vec3& ti, const Vec3& tj, const double* side_i,
                  const double* side_j) {
    if (owns(i) && segments[i].count > 0) PlaneSegments::addTerms(segment_sums + kSegmentSums * i, side_i[0], f, ti, side_i[1], side_i[2]);
    if (owns(j) && segments[j].count > 0)
      PlaneSegments::addTerms(segment_sums + kSegmentSums * j, side_j[0], -1.0 * f, -1.0 * tj, side_j[1], side_j[2]);
  }
  void put(std::size_t k, std::uint32_t i, std::uint32_t j, const Vec3& F, const Vec3& ti, const Vec3& tj) {
    const bool to_i = owns(i), to_j = owns(j);
    if (to_i) addTo(sums, i, 1.0, F, ti);
    if (to_j) addTo(sums, j, -1.0, F, tj);
    if constexpr (!kDirect) {
      if (to_i && to_j) return;
      const std::size_t s = owners->place[k];
      double* f = &nl.force_[3 * s];
      f[0] = F.x; f[1] = F.y; f[2] = F.z;
      if (!to_i) {
        double* a = &nl.torque_first_[3 * s];
        a[0] = ti.x; a[1] = ti.y; a[2] = ti.z;
      }
      if (!to_j) {
        double* b = &nl.torque_second_[3 * s];
        b[0] = tj.x; b[1] = tj.y; b[2] = tj.z;
      }
    }
  }
};

// The batches of range t (all of them with one thread). A range's start is a whole batch or the
// end of the pairs (PairOwners::assign clamps it there), so both ends round up: a range that
// starts at the end holds no batch, not the last one again.
inline std::pair<std::size_t, std::size_t> batchesOf(const PairOwners* owners, int t, std::size_t batches, std::size_t batch) {
  if (!owners) return {0, batches};
  return {(owners->start[t] + batch - 1) / batch, (owners->start[t + 1] + batch - 1) / batch};
}

// Sphere pairs go in batches of consecutive pairs: first which of them touch (one distance
// each), then the contact law over the touching ones in a loop without branches that the
// compiler vectorises, then the results to the sink in pair order. The law's chain of roots and
// divisions is long; a batch lets several pairs' chains run at once (one at a time it was most
// of a settled bed's step).
// The vectorised loops run over whole vectors: the batch is padded with copies of its last
// entry up to a multiple of kLanes (8 doubles, AVX-512), whose results nobody reads. Without
// that, the remainder ran scalar and took most of the time.
constexpr int kLanes = 8;
inline int padded(int count) { return (count + kLanes - 1) / kLanes * kLanes; }
template <class Batch>
void pad(Batch& B) {
  for (int m = B.count; m < padded(B.count); ++m) B.copyEntry(B.count - 1, m);
}

// One lane of a batch's 3 × N component arrays as a vector, and back.
template <int kN>
inline Vec3 lane(const double (&v)[3][kN], int m) {
  return {v[0][m], v[1][m], v[2][m]};
}
template <int kN>
inline void setLane(double (&v)[3][kN], int m, const Vec3& x) {
  v[0][m] = x.x, v[1][m] = x.y, v[2][m] = x.z;
}

template <class Index>
inline void columnsOf8(const double* lines, const Index* idx, double* out, std::size_t stride);
inline void slotColumns(const double* geometry, const double* motion, const std::uint64_t* i, const std::uint64_t* j,
                        double (&gi)[kGeometryValues][kLanes], double (&gj)[kGeometryValues][kLanes],
                        double (&vi)[kMotionValues][kLanes], double (&vj)[kMotionValues][kLanes]);

constexpr int kSphereBatch = 64;
struct SphereBatch {
  int count = 0;
  // 64-bit indices: the narrowest type sets the vector length (a byte array would need 64 lanes).
  std::uint64_t k[kSphereBatch + kLanes], i[kSphereBatch + kLanes], j[kSphereBatch + kLanes];
  double f[3][kSphereBatch + kLanes], ti[3][kSphereBatch + kLanes], tj[3][kSphereBatch + kLanes];
  double xi[3][kSphereBatch + kLanes];  // the new tangential springs (friction), stored back by the caller
  void copyEntry(int from, int to) { k[to] = k[from], i[to] = i[from], j[to] = j[from]; }
  std::uint64_t touches[kSphereBatch];  // per pair of the batch: whether it touches (sphereTouches)
  const double *geometry = nullptr, *motion = nullptr;
};

// Which of pairs [k0, k0 + count) touch, in a loop the compiler vectorises: the loads of several
// pairs go out together. One pair at a time, each pair's test waited on its loads and a branch
// that a packed bed mispredicts, and at 32,000 spheres those loads come from beyond the cache.
// kPacked: eight pairs at a time from both spheres' lines (PackedGeometry), as columns
// (columnsOf8), where the loop below gathers four columns per side.
template <bool kPacked>
__attribute__((noinline)) void sphereTouches(const Particles& p, const NeighborList& nl, std::size_t k0, int count,
                                             SphereBatch& B) {
  const std::uint32_t* F = nl.first_.data() + k0;
  const std::uint32_t* S = nl.second_.data() + k0;
  int q0 = 0;
  if constexpr (kPacked)
    for (; q0 + kLanes <= count; q0 += kLanes) {
      alignas(64) double Gi[kGeometryValues][kLanes], Gj[kGeometryValues][kLanes];
      columnsOf8(B.geometry, F + q0, &Gi[0][0], kLanes);
      columnsOf8(B.geometry, S + q0, &Gj[0][0], kLanes);
#pragma omp simd
      for (int l = 0; l < kLanes; ++l) {
        const double dx = Gi[0][l] - Gj[0][l], dy = Gi[1][l] - Gj[1][l], dz = Gi[2][l] - Gj[2][l];
        const double r2 = dx * dx + dy * dy + dz * dz, Rs = Gi[7][l] + Gj[7][l];
        B.touches[q0 + l] = r2 < Rs * Rs ? 1 : 0;
      }
    }
  const double *X = p.x.data(), *Y = p.y.data(), *Z = p.z.data(), *R = p.radius.data();
#pragma GCC ivdep
  for (int q = q0; q < count; ++q) {
    const std::size_t i = F[q], j = S[q];
    const double dx = X[i] - X[j], dy = Y[i] - Y[j], dz = Z[i] - Z[j];
    const double r2 = dx * dx + dy * dy + dz * dz, Rs = R[i] + R[j];
    B.touches[q] = r2 < Rs * Rs ? 1 : 0;  // a select of 64-bit values: with a bool GCC 12 keeps it scalar
  }
}

#ifdef NEEDLE_AVX512_APPEND
// Appending the touching pairs among 8 consecutive ones, in pair order, with AVX-512's compress:
// compressed in registers and stored whole (a compressing store to memory is slow on AMD's
// cores); the lanes beyond the new entries are written over by the next ones, and the batches
// have room for 8 past their last entry.
inline void appendLanes(std::uint64_t* to, __mmask8 keep, __m512i v) { _mm512_storeu_si512(to, _mm512_maskz_compress_epi64(keep, v)); }
inline void appendLanes(double* to, __mmask8 keep, __m512d v) { _mm512_storeu_pd(to, _mm512_maskz_compress_pd(keep, v)); }
// Pairs k .. k + 7: their indices, and their first and second particles, as 64-bit lanes.
inline __m512i pairsFrom(std::size_t k) {
  return _mm512_add_epi64(_mm512_set1_epi64(static_cast<long long>(k)), _mm512_set_epi64(7, 6, 5, 4, 3, 2, 1, 0));
}
inline __m512i particlesOf(const std::vector<std::uint32_t>& side, std::size_t k) {
  return _mm512_maskz_cvtepu32_epi64(0xff, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(&side[k])));
}
// The pairs among k .. k + 7 that touched and, by `touches`, do not now forget their springs
// (rare: pairs parting this step).
inline void forgetParting(NeighborList& nl, std::size_t k, __mmask8 touches) {
  const __m128i held = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(&nl.touching_[k]));
  for (unsigned parting = _mm_test_epi8_mask(held, held) & 0xffu & ~static_cast<unsigned>(touches); parting; parting &= parting - 1) {
    const std::size_t kp = k + static_cast<std::size_t>(__builtin_ctz(parting));
    std::fill_n(&nl.xi_[3 * kp], 3, 0.0);
    nl.touching_[kp] = 0;
  }
}

// The touching sphere pairs among 8 from q0 appended, and their touching flags set.
inline void appendTouchingGroup(NeighborList& nl, std::size_t k0, int q0, SphereBatch& B) {
  const std::size_t k = k0 + static_cast<std::size_t>(q0);
  const __m512i t = _mm512_loadu_si512(&B.touches[q0]);
  const __mmask8 touches = _mm512_test_epi64_mask(t, t);
  const int m = B.count;
  appendLanes(B.k + m, touches, pairsFrom(k));
  appendLanes(B.i + m, touches, particlesOf(nl.first_, k));
  appendLanes(B.j + m, touches, particlesOf(nl.second_, k));
  B.count += __builtin_popcount(touches);
  forgetParting(nl, k, touches);
  _mm_storel_epi64(reinterpret_cast<__m128i*>(&nl.touching_[k]), _mm_maskz_set1_epi8(touches, 1));
}
#endif

// The contact law for every pair of the batch, on scalar components (OpenMP simd lanes cannot
// hold structs). One function for both sinks, so one thread and several compute identical
// pair forces.
template <bool kFriction, bool kDamping, bool kPacked>
__attribute__((noinline)) void sphereLaw(const Particles& p, const NeighborList& nl, const LawView& law_columns, double dt,
                                         SphereBatch& B) {
  const LawView law = law_columns;  // a local copy (see LawView)
  const double* XI = nl.xi_.data();
  if (B.count == 0) return;
  pad(B);
  const int lanes = padded(B.count);
  for (int m0 = 0; m0 < lanes; m0 += kLanes) {
    // Both spheres' position and radius (columns 0-2, 7 of PackedGeometry) and motion
    // (PackedMotion), from their lines or gathered from the particles' columns.
    alignas(64) double Gi[kGeometryValues][kLanes], Gj[kGeometryValues][kLanes], Vi[kMotionValues][kLanes],
        Vj[kMotionValues][kLanes];
    if constexpr (kPacked) {
      slotColumns(B.geometry, B.motion, B.i + m0, B.j + m0, Gi, Gj, Vi, Vj);
    } else {
#pragma omp simd
      for (int l = 0; l < kLanes; ++l) {
        const std::size_t i = B.i[m0 + l], j = B.j[m0 + l];
        Gi[0][l] = p.x[i], Gi[1][l] = p.y[i], Gi[2][l] = p.z[i], Gi[7][l] = p.radius[i];
        Gj[0][l] = p.x[j], Gj[1][l] = p.y[j], Gj[2][l] = p.z[j], Gj[7][l] = p.radius[j];
        Vi[0][l] = p.vx[i], Vi[1][l] = p.vy[i], Vi[2][l] = p.vz[i], Vi[3][l] = p.wx[i], Vi[4][l] = p.wy[i], Vi[5][l] = p.wz[i];
        Vj[0][l] = p.vx[j], Vj[1][l] = p.vy[j], Vj[2][l] = p.vz[j], Vj[3][l] = p.wx[j], Vj[4][l] = p.wy[j], Vj[5][l] = p.wz[j];
        Vi[6][l] = p.mass[i], Vj[6][l] = p.mass[j];
        Vi[7][l] = static_cast<double>(p.material[i]), Vj[7][l] = static_cast<double>(p.material[j]);
      }
    }
#pragma omp simd
    for (int l = 0; l < kLanes; ++l) {
      const int m = m0 + l;
      const std::size_t k = B.k[m];
      const double Ri = Gi[7][l], Rj = Gj[7][l];
      const double dx = Gi[0][l] - Gj[0][l], dy = Gi[1][l] - Gj[1][l], dz = Gi[2][l] - Gj[2][l];
      const double r = std::sqrt(dx * dx + dy * dy + dz * dz), delta = Ri + Rj - r;
      const double inv = 1.0 / r, nx = dx * inv, ny = dy * inv, nz = dz * inv;
      const double ci = Ri - 0.5 * delta, cj = Rj - 0.5 * delta;
      // v = v_i − v_j − (c_i ω_i + c_j ω_j) × n
      const double sx = ci * Vi[3][l] + cj * Vj[3][l], sy = ci * Vi[4][l] + cj * Vj[4][l], sz = ci * Vi[5][l] + cj * Vj[5][l];
      const double vx = (Vi[0][l] - Vj[0][l]) - (sy * nz - sz * ny), vy = (Vi[1][l] - Vj[1][l]) - (sz * nx - sx * nz),
                   vz = (Vi[2][l] - Vj[2][l]) - (sx * ny - sy * nx);
      // The spring by index, not through a pointer: that is what lets the compiler gather it.
      double ex = XI[3 * k], ey = XI[3 * k + 1], ez = XI[3 * k + 2], fx, fy, fz;
      const std::size_t c = static_cast<std::size_t>(Vi[7][l]) * law.materials + static_cast<std::size_t>(Vj[7][l]);
      const double mstar = kDamping ? reduced(Vi[6][l], Vj[6][l]) : 0.0;
      hertzMindlinLanes<kFriction, kDamping>(law, c, reduced(Ri, Rj), mstar, nx, ny, nz, delta, vx, vy, vz, ex, ey, ez, dt, fx,
                                             fy, fz);
      // n × F, and the torques −c_i (n × F), −c_j (n × F)
      const double qx = ny * fz - nz * fy, qy = nz * fx - nx * fz, qz = nx * fy - ny * fx;
      B.f[0][m] = fx, B.f[1][m] = fy, B.f[2][m] = fz;
      B.ti[0][m] = qx * -ci, B.ti[1][m] = qy * -ci, B.ti[2][m] = qz * -ci;
      B.tj[0][m] = qx * -cj, B.tj[1][m] = qy * -cj, B.tj[2][m] = qz * -cj;
      B.xi[0][m] = ex, B.xi[1][m] = ey, B.xi[2][m] = ez;
    }
  }
}

// Which pair ranges a kernel call computes: all (`only` < 0; on the threads of its own region with
// several), or range `only` alone, on the calling thread (a thread of Simulation's team step).
// End contacts without a spring (an error) are thrown for, or counted into `unheld` where given
// (inside a parallel region, where nothing may throw).
struct KernelPart {
  int only = -1;
  std::size_t* unheld = nullptr;
};

[[noreturn]] void throwUnheld(std::size_t unheld) {
  throw std::logic_error(std::to_string(unheld) + " end contacts of nearly parallel rods had no spring in the neighbour list "
                         "(its bound on how far a rod turns between builds failed)");
}

template <bool kFriction, bool kDamping, bool kDirect, bool kPacked>
std::size_t sphereKernel(Particles& p, NeighborList& nl, const LawView& law, double dt, double* sums,
                         const PairOwners* owners, const PackedLines& packed, KernelPart part) {
  const std::size_t P = nl.pairs(), batches = (P + kSphereBatch - 1) / kSphereBatch;
  std::size_t touching = 0;
  // Contiguous ranges, as every other particle loop: pairs are sorted by first particle, so each
  // thread keeps working on the particles whose data its cache holds.
  const int ranges = owners ? owners->ranges() : 1;
  auto range = [&](int t) {
  std::size_t touching = 0;
  const ThreadShares::Clock clock(owners ? owners->shares : nullptr, t);
  Sink<kDirect> sink{nl, sums, nullptr, nullptr, owners, t};
  const auto [b0, b1] = batchesOf(owners, t, batches, kSphereBatch);
  for (std::size_t b = b0; b < b1; ++b) {
    SphereBatch B;
    B.geometry = packed.geometry, B.motion = packed.motion;
    const std::size_t k0 = b * kSphereBatch;
    const int count = static_cast<int>(std::min<std::size_t>(kSphereBatch, P - k0));
    sphereTouches<kPacked>(p, nl, k0, count, B);
    int q = 0;
#ifdef NEEDLE_AVX512_APPEND
    for (; q + 8 <= count; q += 8) appendTouchingGroup(nl, k0, q, B);
#endif
    for (; q < count; ++q) {
      const std::size_t k = k0 + static_cast<std::size_t>(q);
      if (B.touches[q]) {
        B.k[B.count] = k, B.i[B.count] = nl.first_[k], B.j[B.count] = nl.second_[k];
        ++B.count;
        nl.touching_[k] = 1;
      } else if (nl.touching_[k]) {
        std::fill_n(&nl.xi_[3 * k], 3, 0.0);
        nl.touching_[k] = 0;
      }
    }
    sphereLaw<kFriction, kDamping, kPacked>(p, nl, law, dt, B);
    for (int m = 0; m < B.count; ++m) {
      if constexpr (kFriction) {
        double* xi = &nl.xi_[3 * B.k[m]];
        xi[0] = B.xi[0][m], xi[1] = B.xi[1][m], xi[2] = B.xi[2][m];
      }
      sink.put(B.k[m], static_cast<std::uint32_t>(B.i[m]), static_cast<std::uint32_t>(B.j[m]), lane(B.f, m), lane(B.ti, m),
               lane(B.tj, m));
    }
    touching += static_cast<std::size_t>(B.count);
  }
  return touching;
  };
  if (part.only >= 0) return range(part.only);
#pragma omp parallel for schedule(static, 1) reduction(+ : touching) if (!kDirect)
  for (int t = 0; t < ranges; ++t) touching += range(t);
  return touching;
}

// Rods go in batches of consecutive pairs too: the closest points of the cores of every pair
// (a loop the compiler vectorises), then the contact slots of the pairs that come within
// R_i + R_j (scalar: the parallel blend), then the contact law at every slot of the batch
// (vectorised), then each pair's slots summed in slot order, as one contact at a time did.
constexpr int kCapsuleBatch = 64;
constexpr int kCapsuleSlots = 3 * kCapsuleBatch + kLanes;
struct CapsuleBatch {
  double s[kCapsuleBatch], t[kCapsuleBatch], delta[kCapsuleBatch];  // per pair: closest points, overlap
  // Per pair: both particles' geometry (PackedGeometry's eight values, as columns), from
  // `geometry` (PackedGeometry::of, one line per particle).
  double gi[kGeometryValues][kCapsuleBatch], gj[kGeometryValues][kCapsuleBatch];
  const double *geometry = nullptr, *motion = nullptr;  // PackedGeometry, PackedMotion of every particle
  double p1[3][kCapsuleBatch], p2[3][kCapsuleBatch];                 // per pair: the closest points themselves
  // Per pair: whether its slots need capsuleSlots (nearly parallel, or axes that meet); the others
  // touch at their closest points alone, with weight 1.
  std::uint64_t blend[kCapsuleBatch];
  // Per contact slot of the batch: pair, particles, slot, where its spring is in xi_; axis points
  // a (on i) and b (on j); weight; normal for axes that meet (used where `meet`).
  int count = 0;
  // All 64 bits wide: the narrowest type sets the vector length (a byte array would need 64 lanes).
  std::uint64_t k[kCapsuleSlots], i[kCapsuleSlots], j[kCapsuleSlots], slot[kCapsuleSlots], spring[kCapsuleSlots],
      meet[kCapsuleSlots], active[kCapsuleSlots];
  double a[3][kCapsuleSlots], b[3][kCapsuleSlots], w[kCapsuleSlots], nm[3][kCapsuleSlots];
  // Results: force on i, torques r_i × f and r_j × f, contact point, new spring and birth
  // overlap, and (recording) each side's segment and terms (PlaneSegments).
  double f[3][kCapsuleSlots], ti[3][kCapsuleSlots], tj[3][kCapsuleSlots], xc[3][kCapsuleSlots];
  double xi[3][kCapsuleSlots], offset[kCapsuleSlots], side_i[3][kCapsuleSlots], side_j[3][kCapsuleSlots];
  void copyEntry(int from, int to) {
    k[to] = k[from], i[to] = i[from], j[to] = j[from], slot[to] = slot[from], spring[to] = spring[from], meet[to] = meet[from],
    w[to] = w[from];
    for (int c = 0; c < 3; ++c) a[c][to] = a[c][from], b[c][to] = b[c][from], nm[c][to] = nm[c][from];
  }
};

// Lines idx[0 … 7] of `lines` (8 doubles each, a cache line per particle: PackedGeometry,
// PackedMotion) as 8 columns, out[c · stride + q] = lines[8 idx[q] + c]. With AVX-512 (the macro
// above: the same instruction sets) each line is loaded whole and the eight turned into columns
// by an 8 × 8 transpose (unpacks, then two rounds of 128-bit lane shuffles; their zero-masked
// forms with every lane kept, as the plain ones make GCC 12 warn of an undefined source), where
// eight gathers had been most of the closest-point search's time.
template <class Index>
inline void columnsOf8(const double* lines, const Index* idx, double* out, std::size_t stride) {
  static_assert(kGeometryValues == 8 && kMotionValues == 8, "one line of 8 doubles per particle");
#ifdef NEEDLE_AVX512_APPEND
  __m512d r[8], t[8], u[8];
  for (int m = 0; m < 8; ++m) r[m] = _mm512_load_pd(lines + 8 * static_cast<std::size_t>(idx[m]));
  for (int m = 0; m < 8; m += 2) t[m] = _mm512_maskz_unpacklo_pd(0xff, r[m], r[m + 1]), t[m + 1] = _mm512_maskz_unpackhi_pd(0xff, r[m], r[m + 1]);
  // t[2h], t[2h+1]: values 0, 2, 4, 6 and 1, 3, 5, 7 of lines 2h and 2h + 1, interleaved.
  for (int h = 0; h < 8; h += 4) {
    u[h] = _mm512_maskz_shuffle_f64x2(0xff, t[h], t[h + 2], 0x88);  // 128-bit lanes 0, 2 of each
    u[h + 1] = _mm512_maskz_shuffle_f64x2(0xff, t[h + 1], t[h + 3], 0x88);
    u[h + 2] = _mm512_maskz_shuffle_f64x2(0xff, t[h], t[h + 2], 0xdd);  // lanes 1, 3
    u[h + 3] = _mm512_maskz_shuffle_f64x2(0xff, t[h + 1], t[h + 3], 0xdd);
  }
  for (int c = 0; c < 4; ++c) {
    _mm512_storeu_pd(out + c * stride, _mm512_maskz_shuffle_f64x2(0xff, u[c], u[c + 4], 0x88));
    _mm512_storeu_pd(out + (c + 4) * stride, _mm512_maskz_shuffle_f64x2(0xff, u[c], u[c + 4], 0xdd));
  }
#else
  for (int q = 0; q < 8; ++q)
    for (int c = 0; c < 8; ++c) out[c * stride + q] = lines[8 * static_cast<std::size_t>(idx[q]) + c];
#endif
}

// The geometry of the particles side[q], q = 0 … count − 1, as columns out[c][q]: eight at a
// time (columnsOf8), the rest one value at a time.
inline void geometryColumns(const double* G, const std::uint32_t* side, int count, double (&out)[kGeometryValues][kCapsuleBatch]) {
  int q0 = 0;
  for (; q0 + 8 <= count; q0 += 8) columnsOf8(G, side + q0, &out[0][q0], kCapsuleBatch);
  for (int q = q0; q < count; ++q)
    for (std::size_t c = 0; c < kGeometryValues; ++c) out[c][q] = G[kGeometryValues * side[q] + c];
}

// Eight slots' two particles, i[q] and j[q], as columns of their lines (columnsOf8): geometry
// (PackedGeometry) and motion (PackedMotion) of each side. For the contact laws.
inline void slotColumns(const double* geometry, const double* motion, const std::uint64_t* i, const std::uint64_t* j,
                        double (&gi)[kGeometryValues][kLanes], double (&gj)[kGeometryValues][kLanes],
                        double (&vi)[kMotionValues][kLanes], double (&vj)[kMotionValues][kLanes]) {
  columnsOf8(geometry, i, &gi[0][0], kLanes);
  columnsOf8(geometry, j, &gj[0][0], kLanes);
  columnsOf8(motion, i, &vi[0][0], kLanes);
  columnsOf8(motion, j, &vj[0][0], kLanes);
}

// The closest points of the cores of pairs [k0, k0 + count), and which touching pairs need the
// parallel blend or a chosen normal: the tests of capsuleSlots and capsuleBatch on the same values,
// so a pair left out here is one for which they would give slot 0 alone, at weight 1.
__attribute__((noinline)) void capsuleGeometry(const NeighborList& nl, std::size_t k0, int count, CapsuleBatch& B) {
  geometryColumns(B.geometry, nl.first_.data() + k0, count, B.gi);
  geometryColumns(B.geometry, nl.second_.data() + k0, count, B.gj);
#pragma GCC ivdep
  for (int q = 0; q < count; ++q) {
    const Vec3 ci{B.gi[0][q], B.gi[1][q], B.gi[2][q]}, cj{B.gj[0][q], B.gj[1][q], B.gj[2][q]};
    const Vec3 ai{B.gi[3][q], B.gi[4][q], B.gi[5][q]}, aj{B.gj[3][q], B.gj[4][q], B.gj[5][q]};
    const double hi = B.gi[6][q], hj = B.gj[6][q], Rs = B.gi[7][q] + B.gj[7][q];
    const SegmentPair sc = closestPoints(ci, ai, hi, cj, aj, hj);
    B.s[q] = sc.s, B.t[q] = sc.t;
    setLane(B.p1, q, sc.p1);
    setLane(B.p2, q, sc.p2);
    const double gap2 = norm2(sc.p1 - sc.p2), delta = Rs - std::sqrt(gap2);
    B.delta[q] = delta;
    const double b = dot(ai, aj), sin2 = 1 - b * b;
    // Spelt as selects of 64-bit values: with bools GCC 12 does not vectorise the loop.
    const std::uint64_t parallel = hi > 0 ? (hj > 0 ? (delta > 0 ? (sin2 > kSin6Squared ? 0 : 1) : 0) : 0) : 0;
    B.blend[q] = gap2 > 1e-24 * Rs * Rs ? parallel : 1;
  }
}

// The contact law at every slot of the batch, between axis points a (on i) and b (on j) with
// weight w. `offset` (kOffsets, while a slot holds one): an overlap the contact was born with (see
// Breakage.cpp), not counted as elastic: it relaxes to the overlap as the bodies separate and
// vanishes with the contact. A slot touches (`active`) while the overlap beyond it is positive.
// The contact point and each side's segment terms only with kRecord (breakage reads them).
template <bool kFriction, bool kDamping, bool kRecord, bool kOffsets>
__attribute__((noinline)) void capsuleLaw(const NeighborList& nl, const LawView& law_columns, const PlaneSegments* SEG,
                                          double dt, CapsuleBatch& B) {
  const LawView law = law_columns;  // as in sphereLaw
  const double* XI = nl.xi_.data();
  const double* OFF = nl.offset_.data();
  if (B.count == 0) return;
  pad(B);
  const int lanes = padded(B.count);
  // Eight slots at a time: both particles' lines (PackedGeometry, PackedMotion) as columns
  // (slotColumns), then the law on scalar components, as sphereLaw (OpenMP simd lanes cannot
  // hold structs), over the eight. Gathered per slot from the particles' columns, the 24 values
  // of the two particles had been most of the law's loads.
  for (int m0 = 0; m0 < lanes; m0 += kLanes) {
    alignas(64) double Gi[kGeometryValues][kLanes], Gj[kGeometryValues][kLanes], Vi[kMotionValues][kLanes],
        Vj[kMotionValues][kLanes];
    slotColumns(B.geometry, B.motion, B.i + m0, B.j + m0, Gi, Gj, Vi, Vj);
#pragma omp simd
    for (int l = 0; l < kLanes; ++l) {
      const int m = m0 + l;
      const std::size_t e = 3 * static_cast<std::size_t>(B.k[m]) + B.slot[m], s = B.spring[m];
      const double Ri = Gi[7][l], Rj = Gj[7][l];
      const double ax = B.a[0][m], ay = B.a[1][m], az = B.a[2][m];
      const double dx = ax - B.b[0][m], dy = ay - B.b[1][m], dz = az - B.b[2][m];
      const double dist = std::sqrt(dx * dx + dy * dy + dz * dz), raw = Ri + Rj - dist, off = kOffsets ? OFF[e] : 0.0;
      // max(0, min(off, raw)) spelt out: std::min and std::max take references, and GCC then
      // keeps per-lane copies, and gave this loop no vectorised remainder: the last 8 lanes of a
      // batch ran scalar.
      const double least = raw < off ? raw : off, offset = off > 0 ? (0.0 < least ? least : 0.0) : off;
      const double delta = off > 0 ? raw - offset : raw;
      const bool active = delta > 0;
      // Axes that meet: the normal the caller chose (perpendicular to both).
      const double inv = 1.0 / dist, meet = B.meet[m];
      const double nx = meet ? B.nm[0][m] : dx * inv, ny = meet ? B.nm[1][m] : dy * inv, nz = meet ? B.nm[2][m] : dz * inv;
      const double lever = Ri - 0.5 * delta;
      const double cx = ax - nx * lever, cy = ay - ny * lever, cz = az - nz * lever;  // contact point
      const double rix = cx - Gi[0][l], riy = cy - Gi[1][l], riz = cz - Gi[2][l];
      const double rjx = cx - Gj[0][l], rjy = cy - Gj[1][l], rjz = cz - Gj[2][l];
      // v = v_i + ω_i × r_i − v_j − ω_j × r_j
      const double vx = Vi[0][l] + (Vi[4][l] * riz - Vi[5][l] * riy) - Vj[0][l] - (Vj[4][l] * rjz - Vj[5][l] * rjy);
      const double vy = Vi[1][l] + (Vi[5][l] * rix - Vi[3][l] * riz) - Vj[1][l] - (Vj[5][l] * rjx - Vj[3][l] * rjz);
      const double vz = Vi[2][l] + (Vi[3][l] * riy - Vi[4][l] * rix) - Vj[2][l] - (Vj[3][l] * rjy - Vj[4][l] * rjx);
      double ex = XI[s], ey = XI[s + 1], ez = XI[s + 2], gx, gy, gz;  // by index: gathered
      const std::size_t c = static_cast<std::size_t>(Vi[7][l]) * law.materials + static_cast<std::size_t>(Vj[7][l]);
      const double mstar = kDamping ? reduced(Vi[6][l], Vj[6][l]) : 0.0;
      hertzMindlinLanes<kFriction, kDamping>(law, c, reduced(Ri, Rj), mstar, nx, ny, nz, delta, vx, vy, vz, ex, ey, ez, dt, gx,
                                             gy, gz);
      const double w = B.w[m], fx = gx * w, fy = gy * w, fz = gz * w;
      B.active[m] = active;
      B.offset[m] = raw <= 0 ? 0.0 : offset;
      B.xi[0][m] = active ? ex : 0.0, B.xi[1][m] = active ? ey : 0.0, B.xi[2][m] = active ? ez : 0.0;
      B.f[0][m] = fx, B.f[1][m] = fy, B.f[2][m] = fz;
      B.ti[0][m] = riy * fz - riz * fy, B.ti[1][m] = riz * fx - rix * fz, B.ti[2][m] = rix * fy - riy * fx;
      B.tj[0][m] = rjy * fz - rjz * fy, B.tj[1][m] = rjz * fx - rjx * fz, B.tj[2][m] = rjx * fy - rjy * fx;
      if constexpr (kRecord) {
        const std::size_t i = B.i[m], j = B.j[m];
        B.xc[0][m] = cx, B.xc[1][m] = cy, B.xc[2][m] = cz;
        const double fn = std::sqrt(fx * fx + fy * fy + fz * fz);
        const double zi = rix * Gi[3][l] + riy * Gi[4][l] + riz * Gi[5][l], zj = rjx * Gj[3][l] + rjy * Gj[4][l] + rjz * Gj[5][l];
        const PlaneSegments &gi = SEG[i], &gj = SEG[j];
        const double ki = gi.segmentOf(zi), kj = gj.segmentOf(zj);
        // The particles' radii, not the segments' copies of them (the same values): two gathers fewer.
        B.side_i[0][m] = ki, B.side_i[1][m] = gi.beyondTerm(ki, zi, fn, Ri), B.side_i[2][m] = gi.beforeTerm(ki, zi, fn, Ri);
        B.side_j[0][m] = kj, B.side_j[1][m] = gj.beyondTerm(kj, zj, fn, Rj), B.side_j[2][m] = gj.beforeTerm(kj, zj, fn, Rj);
      }
    }
  }
}

// What the batches add up to.
struct BatchCounts {
  std::size_t touching = 0;  // pairs with a touching slot
  std::size_t unheld = 0;    // end contacts without a spring (an error)
};

// NeighborList::touching_ bits of the end slots (1 and 2). A pair whose end slots do not touch
// holds zero end springs (a slot that does not touch after a step has a zero spring), so unless
// it needs the blend it is one that touches at its closest points alone or is apart.
constexpr std::uint8_t kEndSlotBits = 0b110;

#ifdef NEEDLE_AVX512_APPEND
// Which of the 8 pairs from q0 need capsuleBatch's scalar loop: those that need the blend or a
// chosen normal, or whose end slots touch (kEndSlotBits). The others touch at their closest
// points alone or are apart. A pair may hold end springs and still be one of the others: those
// springs are zero (at weight 0 that loop would only zero them again). Testing for held end
// springs instead had sent 37 % of the settled AR 10 bed's groups to that loop (6 % of its
// pairs hold them).
inline __mmask8 scalarLanes(const NeighborList& nl, std::size_t k0, int q0, const CapsuleBatch& B) {
  const __m512i blend = _mm512_loadu_si512(&B.blend[q0]);
  const __m128i held = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(&nl.touching_[k0 + static_cast<std::size_t>(q0)]));
  const __mmask16 ends = _mm_test_epi8_mask(held, _mm_set1_epi8(static_cast<char>(kEndSlotBits)));
  return static_cast<__mmask8>(_mm512_test_epi64_mask(blend, blend) | (ends & 0xffu));
}

// The slots of the pairs `lanes` among the 8 from q0, none of them scalarLanes', appended
// (appendLanes): what capsuleBatch's loop does for such a pair, 8 at a time. Those that touched
// and now part forget their springs.
inline void appendSimpleLanes(NeighborList& nl, std::size_t k0, int q0, __mmask8 lanes, CapsuleBatch& B) {
  const std::size_t k = k0 + static_cast<std::size_t>(q0);
  const __mmask8 touches = _mm512_mask_cmp_pd_mask(lanes, _mm512_loadu_pd(&B.delta[q0]), _mm512_setzero_pd(), _CMP_GT_OQ);
  const int m = B.count;
  const __m512i kv = pairsFrom(k);
  appendLanes(B.k + m, touches, kv);
  appendLanes(B.spring + m, touches, _mm512_add_epi64(kv, _mm512_add_epi64(kv, kv)));  // 3k: slot 0's spring
  appendLanes(B.i + m, touches, particlesOf(nl.first_, k));
  appendLanes(B.j + m, touches, particlesOf(nl.second_, k));
  _mm512_storeu_si512(B.slot + m, _mm512_setzero_si512());
  _mm512_storeu_si512(B.meet + m, _mm512_setzero_si512());
  _mm512_storeu_pd(B.w + m, _mm512_set1_pd(1.0));
  for (int c = 0; c < 3; ++c) {
    appendLanes(B.a[c] + m, touches, _mm512_loadu_pd(&B.p1[c][q0]));
    appendLanes(B.b[c] + m, touches, _mm512_loadu_pd(&B.p2[c][q0]));
  }
  B.count += __builtin_popcount(touches);
  forgetParting(nl, k, static_cast<__mmask8>(touches | ~lanes));  // (the other lanes are not this call's)
}
#endif

// Batch bt of a rod kernel. kOffsets: the batch may hold a birth overlap (NeighborList::
// offsetsHeldIn); the others run without reading or writing the overlaps, which are all zero
// there, and an overlap of zero changes nothing, so the results are the same.
template <bool kFriction, bool kDamping, bool kDirect, bool kRecord, bool kOffsets>
void capsuleBatch(NeighborList& nl, const LawView& law, double dt, const PlaneSegments* segments,
                  double* segment_sums, Sink<kDirect>& sink, std::size_t bt, CapsuleBatch& B, BatchCounts& n) {
  const std::size_t P = nl.pairs();
  B.count = 0;
  const std::size_t k0 = bt * kCapsuleBatch;
  const int count = static_cast<int>(std::min<std::size_t>(kCapsuleBatch, P - k0));
  capsuleGeometry(nl, k0, count, B);
  // The slots of the pairs whose cores come within R_i + R_j; the others forget their contacts.
  // Eight pairs at a time where none needs the scalar loop below; where some do, the runs of
  // pairs between them eight lanes at a time too, and those pairs one at a time, in pair order.
  // (A group with one such pair had gone one at a time whole: 12.5 % of the settled AR 10 bed's
  // pairs.)
#ifdef NEEDLE_AVX512_APPEND
  int group = -1;       // the current group's first pair, while some of it needs the loop
  unsigned scalar = 0;  // which of its pairs do
#endif
  for (int q = 0; q < count; ++q) {
#ifdef NEEDLE_AVX512_APPEND
    if (!kOffsets && q % 8 == 0 && q + 8 <= count) {
      scalar = scalarLanes(nl, k0, q, B);
      if (!scalar) {
        appendSimpleLanes(nl, k0, q, 0xff, B);
        q += 7;
        continue;
      }
      group = q;
    }
    if (group >= 0 && q < group + 8 && !(scalar >> (q - group) & 1u)) {
      // The pairs from here to the group's next that needs the loop (or its end).
      const unsigned from = static_cast<unsigned>(q - group), later = scalar & ~((1u << from) - 1u);
      const unsigned to = later ? static_cast<unsigned>(__builtin_ctz(later)) : 8u;
      appendSimpleLanes(nl, k0, group, static_cast<__mmask8>(((1u << to) - 1u) & ~((1u << from) - 1u)), B);
      q = group + static_cast<int>(to) - 1;
      continue;
    }
#endif
    const std::size_t k = k0 + q;
    const std::uint32_t i = nl.first_[k], j = nl.second_[k];
    double* xi = &nl.xi_[3 * k];  // slot 0
    if (!kOffsets && !(nl.touching_[k] & kEndSlotBits) && !B.blend[q]) {
      // Most pairs: apart, or touching at their closest points alone, with no end slot touching
      // (kEndSlotBits: the end springs they may hold are zero, as in scalarLanes).
      // Without a branch on which (a coin toss in a packed bed): the slot is written either way
      // and kept only if the pair touches (its normal is not written: see capsuleKernel); a pair
      // that parts forgets its spring. On the settled AR 10 bed this loop costs less than the
      // path below, and clearing springs only where a pair parts (a branch that is predicted)
      // made the pair phase faster (bench/results/HISTORY.md, "Numbers behind the source
      // comments").
      const bool touches = B.delta[q] > 0;
      const int m = B.count;
      B.k[m] = k, B.i[m] = i, B.j[m] = j, B.slot[m] = 0, B.spring[m] = 3 * k, B.meet[m] = 0, B.w[m] = 1.0;
      for (int c = 0; c < 3; ++c) B.a[c][m] = B.p1[c][q], B.b[c][m] = B.p2[c][q];
      B.count += touches;
      if (nl.touching_[k] & !touches) {  // rare (pairs parting this step): a predicted branch
        std::fill_n(xi, 3, 0.0);
        nl.touching_[k] = 0;
      }
      continue;
    }
    double* ends = nl.spring(k, 1);  // slots 1 and 2, if held
    double* off = kOffsets ? &nl.offset_[3 * k] : nullptr;
    if (B.delta[q] <= 0) {
      // A pair that touched forgets. Every slot not touching after a step has a zero spring
      // (below, and the law's), so without birth overlaps nothing else need be cleared. A
      // birth overlap outlives its slot's touching while the overlap is within it, so with
      // them a pair that holds one clears it too: its cores have parted. A test on the
      // centres' distance against the bounding spheres missed rods parting end to end, whose
      // centres are exactly that far apart: their last overlap stayed, took from the pair's
      // next contact and kept offsetsHeld() set.
      if (nl.touching_[k] || (kOffsets && holdsOverlap(off))) {
        std::fill_n(xi, 3, 0.0);
        if (ends) std::fill_n(ends, 6, 0.0);
        if constexpr (kOffsets) std::fill_n(off, 3, 0.0);
      }
      nl.touching_[k] = 0;
      continue;
    }
    // The two particles' geometry from the batch's columns (copies of the same values): the
    // kernel reads the particles' own columns nowhere else, and their loads here missed the
    // cache (bench/results/HISTORY.md, "Changes kept").
    const Vec3 ci{B.gi[0][q], B.gi[1][q], B.gi[2][q]}, cj{B.gj[0][q], B.gj[1][q], B.gj[2][q]};
    const Vec3 ai{B.gi[3][q], B.gi[4][q], B.gi[5][q]}, aj{B.gj[3][q], B.gj[4][q], B.gj[5][q]};
    const double Ri = B.gi[7][q], Rj = B.gj[7][q];
    const SegmentPair sc{B.s[q], B.t[q], ci + B.s[q] * ai, cj + B.t[q] * aj};
    const ContactSlots cs = capsuleSlots(ci, ai, B.gi[6][q], Ri, cj, aj, B.gj[6][q], Rj, sc, B.delta[q]);
    for (int slot = 0; slot < 3; ++slot) {
      double* spring = slot == 0 ? xi : ends ? ends + 3 * (slot - 1) : nullptr;
      if (!(cs.weight[slot] > 0)) {
        if (spring) std::fill_n(spring, 3, 0.0);
        if constexpr (kOffsets)
          if (cs.delta[slot] <= 0) off[slot] = 0;
        continue;
      }
      if (!spring) {  // cannot happen while the list's bound on turning holds (NeighborList::turnBounds)
        ++n.unheld;
        continue;
      }
      const int m = B.count++;
      B.k[m] = k, B.i[m] = i, B.j[m] = j, B.slot[m] = static_cast<std::uint64_t>(slot);
      B.spring[m] = static_cast<std::uint64_t>(spring - nl.xi_.data());
      setLane(B.a, m, cs.a[slot]);
      setLane(B.b, m, cs.b[slot]);
      B.w[m] = cs.weight[slot];
      const double Rs = Ri + Rj;
      B.meet[m] = !(norm2(cs.a[slot] - cs.b[slot]) > 1e-24 * Rs * Rs);
      Vec3 n;
      if (B.meet[m]) {  // a normal perpendicular to both axes (or to i's axis if they are parallel)
        n = cross(ai, aj);
        if (norm2(n) < 1e-20) n = cross(ai, std::abs(ai.z) < 0.9 ? Vec3{0, 0, 1} : Vec3{1, 0, 0});
        n = (1.0 / norm(n)) * n;
      }
      setLane(B.nm, m, n);
    }
  }
  capsuleLaw<kFriction, kDamping, kRecord, kOffsets>(nl, law, segments, dt, B);
  // The second particle's segment sums are a random line of a large array (32 doubles per
  // particle): ask for them now, so that they arrive while the slots below are summed (the
  // load of that line was the kernel's largest stall with recording).
  // (A particle without planes has segment −1 here and no sums: its first line is asked for.)
  if constexpr (kRecord)
    for (int m = 0; m < B.count; ++m) {
      const double seg = B.side_j[0][m] > 0 ? B.side_j[0][m] : 0.0;
      __builtin_prefetch(segment_sums + kSegmentSums * B.j[m] + kSegmentStride * static_cast<std::size_t>(seg), 1);
    }
  // Each pair's touching slots in slot order: their sum, springs, offsets and records.
  for (int m = 0; m < B.count;) {
    const std::size_t k = B.k[m];
    const std::uint32_t i = static_cast<std::uint32_t>(B.i[m]), j = static_cast<std::uint32_t>(B.j[m]);
    Vec3 F, ti, tj;
    int active = 0;
    for (; m < B.count && B.k[m] == k; ++m) {
      const int slot = B.slot[m];
      double* xi = &nl.xi_[B.spring[m]];
      xi[0] = B.xi[0][m], xi[1] = B.xi[1][m], xi[2] = B.xi[2][m];
      if constexpr (kOffsets) nl.offset_[3 * k + slot] = B.offset[m];
      double* rec = kRecord ? nl.recordOf(B.spring[m]) : nullptr;
      if (!B.active[m]) {
        if constexpr (kRecord) std::fill_n(rec, 6, 0.0);
        continue;
      }
      const Vec3 f = lane(B.f, m);
      F += f;
      ti += lane(B.ti, m);
      tj -= lane(B.tj, m);
      if constexpr (kRecord) {
        const Vec3 xc = lane(B.xc, m);
        rec[0] = xc.x, rec[1] = xc.y, rec[2] = xc.z, rec[3] = f.x, rec[4] = f.y, rec[5] = f.z;
        const double si[3] = {B.side_i[0][m], B.side_i[1][m], B.side_i[2][m]};
        const double sj[3] = {B.side_j[0][m], B.side_j[1][m], B.side_j[2][m]};
        sink.putContact(i, j, f, lane(B.ti, m), lane(B.tj, m), si, sj);
      }
      active |= 1 << slot;
    }
    nl.touching_[k] = static_cast<std::uint8_t>(active);
    if (active) {
      sink.put(k, i, j, F, ti, tj);
      ++n.touching;
    }
  }
  // The batch's pairs that still hold a birth overlap, and so whether the next step visits them.
  if constexpr (kOffsets) {
    std::size_t held = 0;
    for (const double* off = &nl.offset_[3 * k0]; off < &nl.offset_[3 * k0] + 3 * count; off += 3) held += holdsOverlap(off);
    nl.setBlockOffsetsHeld(bt, held > 0);
  }
}

// Batches of different threads are different blocks of NeighborList's overlap flags.
static_assert(kCapsuleBatch == NeighborList::kOffsetBlock, "one overlap flag per batch");

template <bool kFriction, bool kDamping, bool kDirect, bool kRecord>
std::size_t capsuleKernel(NeighborList& nl, const LawView& law, double dt, double* sums,
                          const PlaneSegments* segments, double* segment_sums, const PairOwners* owners,
                          const PackedLines& packed, KernelPart part) {
  // Only the slots this step marks touching are written (and read): no clearing of the rest.
  if constexpr (kRecord) nl.contacts_.resize(nl.recordsSize());
  const std::size_t P = nl.pairs(), batches = (P + kCapsuleBatch - 1) / kCapsuleBatch;
  // Birth overlaps are born at breaks and relax within a contact's time: most steps hold none,
  // and the steps that do hold them in a few batches (the overlap path had run for every pair
  // on the steps holding any, a large cost on the agitated bed with breakage:
  // bench/results/HISTORY.md, "Numbers behind the source comments").
  const bool offsets = nl.offsetsHeld();
  const int ranges = owners ? owners->ranges() : 1;
  std::size_t touching = 0, unheld = 0;
  auto range = [&](int t, std::size_t& touching, std::size_t& unheld) {
    const ThreadShares::Clock clock(owners ? owners->shares : nullptr, t);
    Sink<kDirect> sink{nl, sums, segments, segment_sums, owners, t};
    const auto [b0, b1] = batchesOf(owners, t, batches, kCapsuleBatch);
    BatchCounts n;
    // One batch's work space for the range. Its normals are zeroed once: the law reads them only
    // where axes meet, and the slots that touch at their closest points alone do not write them.
    CapsuleBatch B;
    for (auto& c : B.nm) std::fill_n(c, kCapsuleSlots, 0.0);
    B.geometry = packed.geometry;
    B.motion = packed.motion;
    for (std::size_t bt = b0; bt < b1; ++bt) {
      if (offsets && nl.offsetsHeldIn(bt))
        capsuleBatch<kFriction, kDamping, kDirect, kRecord, true>(nl, law, dt, segments, segment_sums, sink, bt, B, n);
      else
        capsuleBatch<kFriction, kDamping, kDirect, kRecord, false>(nl, law, dt, segments, segment_sums, sink, bt, B, n);
    }
    touching += n.touching, unheld += n.unheld;
  };
  if (part.only >= 0) {
    range(part.only, touching, unheld);
  } else {
#pragma omp parallel for schedule(static, 1) reduction(+ : touching, unheld) if (!kDirect)
    for (int t = 0; t < ranges; ++t) range(t, touching, unheld);
  }
  if (part.unheld) {
    *part.unheld += unheld;
    return touching;
  }
  if (unheld) throwUnheld(unheld);
  return touching;
}

// Several threads: the pairs of the particles near a range boundary that lie beyond their
// owner's range, added to their sums in pair order (and, recording, each touching slot to
// their segment sums, from the pair's record: the same operations as the kernel's); for the
// late particles among particles first … last − 1.
void addLate(const Particles& p, const NeighborList& nl, const PairOwners& owners, double* sums,
             const PlaneSegments* segments, double* segment_sums, std::size_t first, std::size_t last) {
  const auto q0 = std::lower_bound(owners.late.begin(), owners.late.end(), first);
  const auto q1 = std::lower_bound(q0, owners.late.end(), last);
  for (auto q = q0; q != q1; ++q) {
    const std::uint32_t i = *q;
    const std::size_t owned_end = owners.start[owners.owner[i] + 1];
    for (std::uint32_t e = nl.start_[i]; e < nl.start_[i + 1]; ++e) {
      const std::uint32_t code = nl.incidence_[e], k = code >> 1;
      if (k < owned_end || !nl.touching_[k]) continue;  // added already, or not touching
      const double sign = (code & 1) ? -1.0 : 1.0;
      if (segment_sums)
        for (int slot = 0; slot < 3; ++slot) {
          if (!(nl.touching_[k] & (1 << slot))) continue;
          const double* r = nl.record(k, slot);
          segments[i].addAt(segment_sums + kSegmentSums * i, p.position(i), p.axis(i), {r[0], r[1], r[2]},
                            sign * Vec3{r[3], r[4], r[5]});
        }
      const std::size_t s = owners.place[k];
      const double* F = &nl.force_[3 * s];
      const double* T = (code & 1) ? &nl.torque_second_[3 * s] : &nl.torque_first_[3 * s];
      addTo(sums, i, sign, {F[0], F[1], F[2]}, {T[0], T[1], T[2]});
    }
  }
}

// Recording serves breakage, whose lists keep the birth overlaps (the kernel visits them only in
// the batches that hold one).
template <bool kF, bool kD, bool kDirect>
std::size_t run(const PairKernel& K, Particles& p, NeighborList& nl, const LawView& law, double dt, double* sums,
                double* segment_sums, const PairOwners* owners, const PackedLines& packed, KernelPart part) {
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
                     double* segment_sums, const PairOwners* owners, const PackedLines& packed, KernelPart part = {}) {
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
  for (std::size_t k = 0; k < nl.pairs(); ++k) work[nl.first_[k]] += nl.touching_[k] ? 1.5 : 0.5;
  return work;
}

}  // namespace

void PairOwners::assign(const NeighborList& nl, std::size_t particles, std::size_t batch, int threads, const ThreadRanges& ranges) {
  const std::size_t P = nl.pairs(), batches = (P + batch - 1) / batch;
  // Range t starts at the batch nearest the first pair of thread t's particles (ThreadRanges):
  // the particles whose sums a range adds are then those the same thread zeroes, integrates and
  // checks in the other particle loops, and their cache lines stay in its core.
  start.assign(threads + 1, P);
  start[0] = 0;
  for (int t = 1; t < threads; ++t) {
    const std::size_t i0 = ranges.of(t, threads, particles).first;
    const std::size_t k0 = std::lower_bound(nl.first_.begin(), nl.first_.end(), i0) - nl.first_.begin();
    start[t] = std::max(start[t - 1], std::min(batches, (k0 + batch / 2) / batch) * batch);
    start[t] = std::min(start[t], P);
  }
  auto rangeOf = [&](std::size_t k) {
    return static_cast<std::int32_t>(std::upper_bound(start.begin(), start.end(), k) - start.begin() - 1);
  };
  owner.assign(particles, -1);
  late.clear();
  generation = nl.generation();
  for (std::size_t i = 0; i < particles; ++i) {
    if (nl.start_[i] == nl.start_[i + 1]) continue;
    // Incidences are in pair order: the first and the last pair of the particle.
    owner[i] = rangeOf(nl.incidence_[nl.start_[i]] >> 1);
    if (rangeOf(nl.incidence_[nl.start_[i + 1] - 1] >> 1) != owner[i]) late.push_back(static_cast<std::uint32_t>(i));
  }
  place.assign(P, kNone);
  stored = 0;
  for (int t = 0; t < threads; ++t)
    for (std::size_t k = start[t]; k < start[t + 1]; ++k)
      if (owner[nl.first_[k]] != t || owner[nl.second_[k]] != t) place[k] = static_cast<std::uint32_t>(stored++);
}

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
        nl.force_.resize(S3);
        nl.torque_first_.resize(S3);
        nl.torque_second_.resize(S3);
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
