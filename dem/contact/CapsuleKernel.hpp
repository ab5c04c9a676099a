// Part of the pair kernel's translation unit (PairForces.cpp), included by it alone: the
// capsule kernel (closest points of the cores, contact slots, the law at every slot).
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>

#include "dem/contact/CapsuleContacts.hpp"
#include "dem/contact/HertzMindlin.hpp"
#include "dem/contact/PairLanes.hpp"
#include "dem/contact/PlaneSegments.hpp"
#include "dem/geometry/SegmentDistance.hpp"

namespace needle::dem {
namespace {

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
  // Per contact slot of the batch: pair, particles, slot, where its spring is in ContactHistory::xi; axis points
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


// The geometry of the particles side[q], q = 0 … count − 1, as columns out[c][q]: eight at a
// time (columnsOf8), the rest one value at a time.
inline void geometryColumns(const double* G, const std::uint32_t* side, int count, double (&out)[kGeometryValues][kCapsuleBatch]) {
  int q0 = 0;
  for (; q0 + 8 <= count; q0 += 8) columnsOf8(G, side + q0, &out[0][q0], kCapsuleBatch);
  for (int q = q0; q < count; ++q)
    for (std::size_t c = 0; c < kGeometryValues; ++c) out[c][q] = G[kGeometryValues * side[q] + c];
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
  const double* XI = nl.history().xi.data();
  const double* OFF = nl.history().offset.data();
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

// ContactHistory::touching bits of the end slots (1 and 2). A pair whose end slots do not touch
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
  const __m128i held = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(&nl.history().touching[k0 + static_cast<std::size_t>(q0)]));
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

// Pair k (the batch's q-th) on capsuleBatch's scalar path: its touching slots appended to the
// batch, or, where its cores have parted, its contacts forgotten.
template <bool kOffsets>
inline void appendPairSlots(NeighborList& nl, std::size_t k, int q, CapsuleBatch& B, BatchCounts& n) {
  ContactHistory& h = nl.history();
  const std::uint32_t i = nl.first_[k], j = nl.second_[k];
  double* xi = &h.xi[3 * k];  // slot 0
  if (!kOffsets && !(h.touching[k] & kEndSlotBits) && !B.blend[q]) {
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
    if (h.touching[k] & !touches) {  // rare (pairs parting this step): a predicted branch
      std::fill_n(xi, 3, 0.0);
      h.touching[k] = 0;
    }
    return;
  }
  double* ends = h.spring(k, 1);  // slots 1 and 2, if held
  double* off = kOffsets ? &h.offset[3 * k] : nullptr;
  if (B.delta[q] <= 0) {
    // A pair that touched forgets. Every slot not touching after a step has a zero spring
    // (below, and the law's), so without birth overlaps nothing else need be cleared. A
    // birth overlap outlives its slot's touching while the overlap is within it, so with
    // them a pair that holds one clears it too: its cores have parted. A test on the
    // centres' distance against the bounding spheres missed rods parting end to end, whose
    // centres are exactly that far apart: their last overlap stayed, took from the pair's
    // next contact and kept offsetsHeld() set.
    if (h.touching[k] || (kOffsets && holdsOverlap(off))) {
      std::fill_n(xi, 3, 0.0);
      if (ends) std::fill_n(ends, 6, 0.0);
      if constexpr (kOffsets) std::fill_n(off, 3, 0.0);
    }
    h.touching[k] = 0;
    return;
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
    B.spring[m] = static_cast<std::uint64_t>(spring - h.xi.data());
    setLane(B.a, m, cs.a[slot]);
    setLane(B.b, m, cs.b[slot]);
    B.w[m] = cs.weight[slot];
    const double Rs = Ri + Rj;
    B.meet[m] = !(norm2(cs.a[slot] - cs.b[slot]) > 1e-24 * Rs * Rs);
    Vec3 nm;
    if (B.meet[m]) {  // a normal perpendicular to both axes (or to i's axis if they are parallel)
      nm = cross(ai, aj);
      if (norm2(nm) < 1e-20) nm = cross(ai, std::abs(ai.z) < 0.9 ? Vec3{0, 0, 1} : Vec3{1, 0, 0});
      nm = (1.0 / norm(nm)) * nm;
    }
    setLane(B.nm, m, nm);
  }
}

// After the law: each pair's touching slots in slot order, their springs, overlaps and records
// stored, and the pair's sum handed to the sink.
template <bool kDirect, bool kRecord, bool kOffsets>
inline void storeSlots(ContactHistory& h, Sink<kDirect>& sink, const CapsuleBatch& B, BatchCounts& n) {
  for (int m = 0; m < B.count;) {
    const std::size_t k = B.k[m];
    const std::uint32_t i = static_cast<std::uint32_t>(B.i[m]), j = static_cast<std::uint32_t>(B.j[m]);
    Vec3 F, ti, tj;
    int active = 0;
    for (; m < B.count && B.k[m] == k; ++m) {
      const int slot = B.slot[m];
      double* xi = &h.xi[B.spring[m]];
      xi[0] = B.xi[0][m], xi[1] = B.xi[1][m], xi[2] = B.xi[2][m];
      if constexpr (kOffsets) h.offset[3 * k + slot] = B.offset[m];
      double* rec = kRecord ? h.recordOf(B.spring[m]) : nullptr;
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
    h.touching[k] = static_cast<std::uint8_t>(active);
    if (active) {
      sink.put(k, i, j, F, ti, tj);
      ++n.touching;
    }
  }
}

// Batch bt of a rod kernel. kOffsets: the batch may hold a birth overlap (ContactHistory::
// offsetsHeldIn); the others run without reading or writing the overlaps, which are all zero
// there, and an overlap of zero changes nothing, so the results are the same.
template <bool kFriction, bool kDamping, bool kDirect, bool kRecord, bool kOffsets>
void capsuleBatch(NeighborList& nl, const LawView& law, double dt, const PlaneSegments* segments,
                  double* segment_sums, Sink<kDirect>& sink, std::size_t bt, CapsuleBatch& B, BatchCounts& n) {
  ContactHistory& h = nl.history();
  const std::size_t P = nl.pairs();
  B.count = 0;
  const std::size_t k0 = bt * kCapsuleBatch;
  const int count = static_cast<int>(std::min<std::size_t>(kCapsuleBatch, P - k0));
  capsuleGeometry(nl, k0, count, B);
  // The slots of the pairs whose cores come within R_i + R_j; the others forget their contacts.
  // Eight pairs at a time where none needs the scalar path (appendPairSlots); where some do,
  // the runs of pairs between them eight lanes at a time too, and those pairs one at a time, in
  // pair order. (A group with one such pair had gone one at a time whole: 12.5 % of the settled
  // AR 10 bed's pairs.)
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
    appendPairSlots<kOffsets>(nl, k0 + q, q, B, n);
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
  storeSlots<kDirect, kRecord, kOffsets>(h, sink, B, n);
  // The batch's pairs that still hold a birth overlap, and so whether the next step visits them.
  if constexpr (kOffsets) {
    std::size_t held = 0;
    for (const double* off = &h.offset[3 * k0]; off < &h.offset[3 * k0] + 3 * count; off += 3) held += holdsOverlap(off);
    h.setBlockOffsetsHeld(bt, held > 0);
  }
}

// Batches of different threads are different blocks of ContactHistory's overlap flags.
static_assert(kCapsuleBatch == ContactHistory::kOffsetBlock, "one overlap flag per batch");

template <bool kFriction, bool kDamping, bool kDirect, bool kRecord>
std::size_t capsuleKernel(NeighborList& nl, const LawView& law, double dt, double* sums,
                          const PlaneSegments* segments, double* segment_sums, PairOwners* owners,
                          const PackedLines& packed, KernelPart part) {
  ContactHistory& h = nl.history();
  // Only the slots this step marks touching are written (and read): no clearing of the rest.
  if constexpr (kRecord) h.records.resize(h.recordsSize());
  const std::size_t P = nl.pairs(), batches = (P + kCapsuleBatch - 1) / kCapsuleBatch;
  // Birth overlaps are born at breaks and relax within a contact's time: most steps hold none,
  // and the steps that do hold them in a few batches (the overlap path had run for every pair
  // on the steps holding any, a large cost on the agitated bed with breakage:
  // bench/results/HISTORY.md, "Numbers behind the source comments").
  const bool offsets = h.offsetsHeld();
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
      if (offsets && h.offsetsHeldIn(bt))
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
  const ContactHistory& h = nl.history();
  const auto q0 = std::lower_bound(owners.late.begin(), owners.late.end(), first);
  const auto q1 = std::lower_bound(q0, owners.late.end(), last);
  for (auto q = q0; q != q1; ++q) {
    const std::uint32_t i = *q;
    const std::size_t owned_end = owners.start[owners.owner[i] + 1];
    for (std::uint32_t e = nl.start_[i]; e < nl.start_[i + 1]; ++e) {
      const std::uint32_t code = nl.incidence_[e], k = code >> 1;
      if (k < owned_end || !h.touching[k]) continue;  // added already, or not touching
      const double sign = (code & 1) ? -1.0 : 1.0;
      if (segment_sums)
        for (int slot = 0; slot < 3; ++slot) {
          if (!(h.touching[k] & (1 << slot))) continue;
          const double* r = h.record(k, slot);
          segments[i].addAt(segment_sums + kSegmentSums * i, p.position(i), p.axis(i), {r[0], r[1], r[2]},
                            sign * Vec3{r[3], r[4], r[5]});
        }
      const std::size_t s = owners.place[k];
      const double* F = &owners.force[3 * s];
      const double* T = (code & 1) ? &owners.torque_second[3 * s] : &owners.torque_first[3 * s];
      addTo(sums, i, sign, {F[0], F[1], F[2]}, {T[0], T[1], T[2]});
    }
  }
}

// Recording serves breakage, whose lists keep the birth overlaps (the kernel visits them only in
// the batches that hold one).

}  // namespace
}  // namespace needle::dem
