// Part of the pair kernel's translation unit (PairForces.cpp), included by it alone: the
// sphere kernel (Eqs. 1–2 between spheres), batch by batch.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>

#include "dem/contact/HertzMindlin.hpp"
#include "dem/contact/PairLanes.hpp"

namespace needle::dem {
namespace {

// Sphere pairs go in batches of consecutive pairs: first which of them touch (one distance
// each), then the contact law over the touching ones in a loop without branches that the
// compiler vectorises, then the results to the sink in pair order. The law's chain of roots and
// divisions is long; a batch lets several pairs' chains run at once (one at a time it was most
// of a settled bed's step).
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
  _mm_storel_epi64(reinterpret_cast<__m128i*>(&nl.history().touching[k]), _mm_maskz_set1_epi8(touches, 1));
}
#endif

// The contact law for every pair of the batch, on scalar components (OpenMP simd lanes cannot
// hold structs). One function for both sinks, so one thread and several compute identical
// pair forces.
template <bool kFriction, bool kDamping, bool kPacked>
__attribute__((noinline)) void sphereLaw(const Particles& p, const NeighborList& nl, const LawView& law_columns, double dt,
                                         SphereBatch& B) {
  const LawView law = law_columns;  // a local copy (see LawView)
  const double* XI = nl.history().xi.data();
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


template <bool kFriction, bool kDamping, bool kDirect, bool kPacked>
std::size_t sphereKernel(Particles& p, NeighborList& nl, const LawView& law, double dt, double* sums,
                         PairOwners* owners, const PackedLines& packed, KernelPart part) {
  ContactHistory& h = nl.history();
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
        h.touching[k] = 1;
      } else if (h.touching[k]) {
        std::fill_n(&h.xi[3 * k], 3, 0.0);
        h.touching[k] = 0;
      }
    }
    sphereLaw<kFriction, kDamping, kPacked>(p, nl, law, dt, B);
    for (int m = 0; m < B.count; ++m) {
      if constexpr (kFriction) {
        double* xi = &h.xi[3 * B.k[m]];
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

}  // namespace
}  // namespace needle::dem
