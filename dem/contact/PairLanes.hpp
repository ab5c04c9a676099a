// Parts of the pair kernel's translation unit (PairForces.cpp), included by it alone: the
// lanes, sums and sinks both kernels share. One unit, so the compiler inlines across the parts
// and compiles them all with the batched-loop options (dem/CMakeLists.txt).
#pragma once
// AVX-512 with what the appending of touching pairs uses (compress: F; 8-lane masks and
// byte tests: VL, BW; 64-bit lanes: DQ). Without it, those pairs go one at a time.
#if defined(__AVX512F__) && defined(__AVX512VL__) && defined(__AVX512BW__) && defined(__AVX512DQ__)
#define NEEDLE_AVX512_APPEND 1
#include <immintrin.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>

#include "dem/contact/PairForces.hpp"

namespace needle::dem {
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
  PairOwners* owners = nullptr;  // several threads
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
      double* f = &owners->force[3 * s];
      f[0] = F.x; f[1] = F.y; f[2] = F.z;
      if (!to_i) {
        double* a = &owners->torque_first[3 * s];
        a[0] = ti.x; a[1] = ti.y; a[2] = ti.z;
      }
      if (!to_j) {
        double* b = &owners->torque_second[3 * s];
        b[0] = tj.x; b[1] = tj.y; b[2] = tj.z;
      }
    }
  }
};

// The batches of range t (all of them with one thread). A range's start is a whole batch or the
// end of the pairs (PairOwners::assign clamps it there), so both ends round up: a range that
// starts at the end holds no batch, not the last one again.
inline std::pair<std::size_t, std::size_t> batchesOf(PairOwners* owners, int t, std::size_t batches, std::size_t batch) {
  if (!owners) return {0, batches};
  return {(owners->start[t] + batch - 1) / batch, (owners->start[t + 1] + batch - 1) / batch};
}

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
  ContactHistory& h = nl.history();
  const __m128i held = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(&h.touching[k]));
  for (unsigned parting = _mm_test_epi8_mask(held, held) & 0xffu & ~static_cast<unsigned>(touches); parting; parting &= parting - 1) {
    const std::size_t kp = k + static_cast<std::size_t>(__builtin_ctz(parting));
    std::fill_n(&h.xi[3 * kp], 3, 0.0);
    h.touching[kp] = 0;
  }
}

#endif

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

}  // namespace
}  // namespace needle::dem
