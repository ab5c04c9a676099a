// See PairForces.hpp.
#include "dem/sim/Parallel.hpp"
#include "dem/contact/PairForces.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>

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

constexpr std::size_t kRecordStride = NeighborList::kRecordStride;

// Where a pair's result goes: straight into per-particle sums (one thread, pairs visited in
// order), or into the pair's slot for accumulate() to sum per particle (several threads).
template <bool kDirect>
struct Sink {
  NeighborList& nl;
  double* sums;  // particles × 6 (direct only)
  double* loads = nullptr;  // particles × 2 (direct, recording only)
  // Σ|f| and Σ|f||z| of a pair's slots for its two particles: to the particles (direct) or
  // into the pair's record after its slots (several threads; accumulate() sums them).
  void putLoads(std::size_t k, std::uint32_t i, std::uint32_t j, const double* m) {
    if constexpr (kDirect) {
      loads[2 * i] += m[0];
      loads[2 * i + 1] += m[1];
      loads[2 * j] += m[0];
      loads[2 * j + 1] += m[2];
    } else {
      std::copy_n(m, 3, &nl.contacts_[kRecordStride * k + 18]);
    }
  }
  void put(std::size_t k, std::uint32_t i, std::uint32_t j, const Vec3& F, const Vec3& ti, const Vec3& tj) {
    if constexpr (kDirect) {
      double* a = sums + 6 * i;
      double* b = sums + 6 * j;
      a[0] += F.x; a[1] += F.y; a[2] += F.z; a[3] += ti.x; a[4] += ti.y; a[5] += ti.z;
      b[0] -= F.x; b[1] -= F.y; b[2] -= F.z; b[3] += tj.x; b[4] += tj.y; b[5] += tj.z;
    } else {
      double* f = &nl.force_[3 * k];
      double* a = &nl.torque_first_[3 * k];
      double* b = &nl.torque_second_[3 * k];
      f[0] = F.x; f[1] = F.y; f[2] = F.z;
      a[0] = ti.x; a[1] = ti.y; a[2] = ti.z;
      b[0] = tj.x; b[1] = tj.y; b[2] = tj.z;
    }
  }
};

// Sphere pairs go in batches of consecutive pairs: first which of them touch (one distance
// each), then the contact law over the touching ones in a loop without branches that the
// compiler vectorises, then the results to the sink in pair order. The law's chain of roots and
// divisions is long; a batch lets several pairs' chains run at once (one at a time it was 70 %
// of a settled bed's step).
constexpr int kSphereBatch = 64;
struct SphereBatch {
  int count = 0;
  std::uint32_t k[kSphereBatch], i[kSphereBatch], j[kSphereBatch];
  double f[3][kSphereBatch], ti[3][kSphereBatch], tj[3][kSphereBatch];
  double xi[3][kSphereBatch];  // the new tangential springs (friction), stored back by the caller
};

// The law of hertzMindlinFast for every pair of the batch, with the sliding case a selection
// instead of a branch: the same operations in the same order, so the same forces bit for bit.
// One function for both sinks, so one thread and several compute identical pair forces.
template <bool kFriction, bool kDamping>
__attribute__((noinline)) void sphereLaw(const Particles& p, NeighborList& nl, double dt, SphereBatch& B) {
  const double *X = p.x.data(), *Y = p.y.data(), *Z = p.z.data(), *R = p.radius.data();
  const double *VX = p.vx.data(), *VY = p.vy.data(), *VZ = p.vz.data();
  const double *WX = p.wx.data(), *WY = p.wy.data(), *WZ = p.wz.data();
  const ContactConstants* K = nl.constants_.data();
  const double* XI = nl.xi_.data();
#pragma omp simd
  for (int m = 0; m < B.count; ++m) {
    const std::uint32_t k = B.k[m], i = B.i[m], j = B.j[m];
    const double dx = X[i] - X[j], dy = Y[i] - Y[j], dz = Z[i] - Z[j];
    const double r = std::sqrt(dx * dx + dy * dy + dz * dz), delta = R[i] + R[j] - r;
    const double inv = 1.0 / r, nx = inv * dx, ny = inv * dy, nz = inv * dz;
    const double ci = R[i] - 0.5 * delta, cj = R[j] - 0.5 * delta;
    // v = v_i − v_j − (c_i ω_i + c_j ω_j) × n
    const double sx = ci * WX[i] + cj * WX[j], sy = ci * WY[i] + cj * WY[j], sz = ci * WZ[i] + cj * WZ[j];
    const double vx = (VX[i] - VX[j]) - (sy * nz - sz * ny), vy = (VY[i] - VY[j]) - (sz * nx - sx * nz),
                 vz = (VZ[i] - VZ[j]) - (sx * ny - sy * nx);
    const ContactConstants& c = K[k];
    const double sqrtRd = std::sqrt(c.Rstar * delta);
    const double quart = kDamping ? std::sqrt(sqrtRd) : 0.0;
    const double vn = vx * nx + vy * ny + vz * nz;
    double Fn = c.kn * sqrtRd * delta;
    if constexpr (kDamping) Fn += c.cn * quart * vn;
    double fx = Fn * nx, fy = Fn * ny, fz = Fn * nz;
    if constexpr (kFriction) {
      const double tx = vx - vn * nx, ty = vy - vn * ny, tz = vz - vn * nz;
      const std::size_t k3 = 3 * static_cast<std::size_t>(k);  // indices, not a pointer: gathers
      double ex = XI[k3] + dt * tx, ey = XI[k3 + 1] + dt * ty, ez = XI[k3 + 2] + dt * tz;
      const double en = ex * nx + ey * ny + ez * nz;
      ex -= en * nx, ey -= en * ny, ez -= en * nz;
      const double kt = c.kt * sqrtRd;
      double gx = -kt * ex, gy = -kt * ey, gz = -kt * ez;
      const double Ft2 = gx * gx + gy * gy + gz * gz, cap = c.mu * std::abs(Fn);
      const bool slide = Ft2 > cap * cap;
      // Sliding: the spring capped at μ|Fn| and its length to match; sticking: plus damping.
      const double scale = cap / std::sqrt(slide ? Ft2 : 1.0), back = -1.0 / kt;
      const double ctq = kDamping ? c.ct * quart : 0.0;
      const double sx_ = gx * scale, sy_ = gy * scale, sz_ = gz * scale;
      gx = slide ? sx_ : (kDamping ? gx + ctq * tx : gx);
      gy = slide ? sy_ : (kDamping ? gy + ctq * ty : gy);
      gz = slide ? sz_ : (kDamping ? gz + ctq * tz : gz);
      B.xi[0][m] = slide ? back * sx_ : ex, B.xi[1][m] = slide ? back * sy_ : ey, B.xi[2][m] = slide ? back * sz_ : ez;
      fx += gx, fy += gy, fz += gz;
    }
    // n × F, and the torques −c_i (n × F), −c_j (n × F)
    const double qx = ny * fz - nz * fy, qy = nz * fx - nx * fz, qz = nx * fy - ny * fx;
    B.f[0][m] = fx, B.f[1][m] = fy, B.f[2][m] = fz;
    B.ti[0][m] = -ci * qx, B.ti[1][m] = -ci * qy, B.ti[2][m] = -ci * qz;
    B.tj[0][m] = -cj * qx, B.tj[1][m] = -cj * qy, B.tj[2][m] = -cj * qz;
  }
}

template <bool kFriction, bool kDamping, bool kDirect>
std::size_t sphereKernel(Particles& p, NeighborList& nl, const MaterialTable&, double dt, double* sums) {
  const std::size_t P = nl.pairs(), batches = (P + kSphereBatch - 1) / kSphereBatch;
  std::size_t touching = 0;
  Sink<kDirect> sink{nl, sums};
  // Static blocks, as every other particle loop: pairs are sorted by first particle, so each
  // thread keeps working on the particles whose data its cache holds.
#pragma omp parallel for schedule(static) reduction(+ : touching) if (!kDirect)
  for (std::size_t b = 0; b < batches; ++b) {
    SphereBatch B;
    for (std::size_t k = b * kSphereBatch; k < std::min(P, (b + 1) * kSphereBatch); ++k) {
      const std::uint32_t i = nl.first_[k], j = nl.second_[k];
      const double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j], dz = p.z[i] - p.z[j];
      const double r2 = dx * dx + dy * dy + dz * dz, Rs = p.radius[i] + p.radius[j];
      if (r2 < Rs * Rs) {
        B.k[B.count] = static_cast<std::uint32_t>(k), B.i[B.count] = i, B.j[B.count] = j;
        ++B.count;
        nl.touching_[k] = 1;
      } else if (nl.touching_[k]) {
        std::fill_n(&nl.xi_[3 * k], 3, 0.0);
        nl.touching_[k] = 0;
      }
    }
    sphereLaw<kFriction, kDamping>(p, nl, dt, B);
    for (int m = 0; m < B.count; ++m) {
      if constexpr (kFriction) {
        double* xi = &nl.xi_[3 * B.k[m]];
        xi[0] = B.xi[0][m], xi[1] = B.xi[1][m], xi[2] = B.xi[2][m];
      }
      sink.put(B.k[m], B.i[m], B.j[m], {B.f[0][m], B.f[1][m], B.f[2][m]}, {B.ti[0][m], B.ti[1][m], B.ti[2][m]},
               {B.tj[0][m], B.tj[1][m], B.tj[2][m]});
    }
    touching += static_cast<std::size_t>(B.count);
  }
  return touching;
}

// One contact between axis points a (on i) and b (on j), weight w; adds to F and torques, and
// with kRecord writes the contact point and the force on i into rec (6 doubles, for breakage)
// and adds |f|, |f||z_i|, |f||z_j| to loads.
// `offset`: an overlap the contact was born with (breakage, see Breakage.cpp), not counted as
// elastic: it relaxes to the overlap as the bodies separate and vanishes with the contact.
template <bool kFriction, bool kDamping, bool kRecord>
inline bool capsuleContact(const Particles& p, std::uint32_t i, std::uint32_t j, const Vec3& a, const Vec3& b,
                           const ContactConstants& kc, double w, Vec3& xi, double& offset, double dt, Vec3& F, Vec3& ti,
                           Vec3& tj, double* rec, double* loads) {
  const double Ri = p.radius[i], Rj = p.radius[j];
  const Vec3 d = a - b;
  const double dist = norm(d);
  double delta = Ri + Rj - dist;
  if (offset > 0) {
    offset = std::max(0.0, std::min(offset, delta));
    delta -= offset;
  }
  if (delta <= 0) {
    xi = Vec3{};
    if constexpr (kRecord) std::fill_n(rec, 6, 0.0);
    return false;
  }
  Vec3 n;
  if (dist > 1e-12 * (Ri + Rj)) {
    n = (1.0 / dist) * d;
  } else {  // axes meet: a normal perpendicular to both (or to i's axis if they are parallel)
    n = cross(p.axis(i), p.axis(j));
    if (norm2(n) < 1e-20) n = cross(p.axis(i), std::abs(p.az[i]) < 0.9 ? Vec3{0, 0, 1} : Vec3{1, 0, 0});
    n = (1.0 / norm(n)) * n;
  }
  const Vec3 xc = a - (Ri - 0.5 * delta) * n;
  const Vec3 ri = xc - p.position(i), rj = xc - p.position(j);
  const Vec3 v = p.velocity(i) + cross(p.omega(i), ri) - p.velocity(j) - cross(p.omega(j), rj);
  const ContactResult c = hertzMindlinFast<kFriction, kDamping>(kc, n, delta, v, xi, dt);
  const Vec3 f = w * c.force;
  F += f;
  ti += cross(ri, f);
  tj -= cross(rj, f);
  if constexpr (kRecord) {
    rec[0] = xc.x, rec[1] = xc.y, rec[2] = xc.z, rec[3] = f.x, rec[4] = f.y, rec[5] = f.z;
    const double fn = norm(f);
    loads[0] += fn;
    loads[1] += fn * std::abs(dot(ri, p.axis(i)));
    loads[2] += fn * std::abs(dot(rj, p.axis(j)));
  }
  return true;
}

template <bool kFriction, bool kDamping, bool kDirect, bool kRecord>
std::size_t capsuleKernel(Particles& p, NeighborList& nl, const MaterialTable&, double dt, double* sums, double* loads) {
  // Only the slots this step marks touching are written (and read): no clearing of the rest.
  if constexpr (kRecord) nl.contacts_.resize(nl.pairs() * kRecordStride);
  const std::size_t P = nl.pairs();
  std::size_t touching = 0;
  Sink<kDirect> sink{nl, sums, loads};
#pragma omp parallel for schedule(static) reduction(+ : touching) if (!kDirect)
  for (std::size_t k = 0; k < P; ++k) {
    const std::uint32_t i = nl.first_[k], j = nl.second_[k];
    const Vec3 ci = p.position(i), cj = p.position(j), ai = p.axis(i), aj = p.axis(j);
    const double hi = p.half[i], hj = p.half[j], Ri = p.radius[i], Rj = p.radius[j];
    Vec3* xi = reinterpret_cast<Vec3*>(&nl.xi_[9 * k]);
    // Cheap rejection on the bounding spheres of the two capsules.
    const double reach = Ri + Rj + hi + hj;
    if (norm2(ci - cj) >= reach * reach) {
      if (nl.touching_[k]) {
        xi[0] = xi[1] = xi[2] = Vec3{};
        std::fill_n(&nl.offset_[3 * k], 3, 0.0);
        nl.touching_[k] = 0;
      }
      continue;
    }
    double* rec = kRecord ? &nl.contacts_[kRecordStride * k] : nullptr;
    double measures[3] = {0, 0, 0};
    const ContactConstants& kc = nl.constants_[k];
    double* off = &nl.offset_[3 * k];
    Vec3 F, ti, tj;
    int active = 0;
    const ContactSlots cs = capsuleSlots(ci, ai, hi, Ri, cj, aj, hj, Rj);
    for (int slot = 0; slot < 3; ++slot) {
      if (cs.weight[slot] > 0 &&
          capsuleContact<kFriction, kDamping, kRecord>(p, i, j, cs.a[slot], cs.b[slot], kc, cs.weight[slot], xi[slot], off[slot], dt,
                                                        F, ti, tj, kRecord ? rec + 6 * slot : nullptr, measures)) {
        active |= 1 << slot;
      } else {
        xi[slot] = Vec3{};
        if (cs.delta[slot] <= 0) off[slot] = 0;
      }
    }
    nl.touching_[k] = static_cast<std::uint8_t>(active);
    if (active) {
      sink.put(k, i, j, F, ti, tj);
      if constexpr (kRecord) sink.putLoads(k, i, j, measures);
      ++touching;
    }
  }
  return touching;
}

// Two-pass mode: each particle sums its touching pairs in list order (and their load measures
// when recording).
void accumulate(Particles& p, const NeighborList& nl, double* sums, double* loads) {
  const std::size_t n = p.size();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    double* s = sums + 6 * i;
    std::fill_n(s, 6, 0.0);
    if (loads) loads[2 * i] = loads[2 * i + 1] = 0.0;
    for (std::uint32_t e = nl.start_[i]; e < nl.start_[i + 1]; ++e) {
      const std::uint32_t code = nl.incidence_[e], k = code >> 1;
      if (!nl.touching_[k]) continue;
      if (loads) {
        const double* m = &nl.contacts_[kRecordStride * k + 18];
        loads[2 * i] += m[0];
        loads[2 * i + 1] += (code & 1) ? m[2] : m[1];
      }
      const double* F = &nl.force_[3 * k];
      const double* T = (code & 1) ? &nl.torque_second_[3 * k] : &nl.torque_first_[3 * k];
      const double sg = (code & 1) ? -1.0 : 1.0;
      for (int d = 0; d < 3; ++d) {
        s[d] += sg * F[d];
        s[3 + d] += T[d];
      }
    }
  }
}

template <bool kF, bool kD, bool kDirect>
std::size_t run(const PairKernel& K, Particles& p, NeighborList& nl, const MaterialTable& mt, double dt, double* sums,
                double* loads) {
  if (K.spheres) return sphereKernel<kF, kD, kDirect>(p, nl, mt, dt, sums);
  return K.record ? capsuleKernel<kF, kD, kDirect, true>(p, nl, mt, dt, sums, loads)
                  : capsuleKernel<kF, kD, kDirect, false>(p, nl, mt, dt, sums, loads);
}

template <bool kDirect>
std::size_t runFlags(const PairKernel& K, Particles& p, NeighborList& nl, const MaterialTable& mt, double dt, double* sums,
                     double* loads) {
  if (K.friction)
    return K.damping ? run<true, true, kDirect>(K, p, nl, mt, dt, sums, loads)
                     : run<true, false, kDirect>(K, p, nl, mt, dt, sums, loads);
  return K.damping ? run<false, true, kDirect>(K, p, nl, mt, dt, sums, loads)
                   : run<false, false, kDirect>(K, p, nl, mt, dt, sums, loads);
}

}  // namespace

std::size_t PairKernel::apply(Particles& p, NeighborList& nl, const MaterialTable& mt, double dt) const {
  const std::size_t n = p.size();
  std::vector<double>& sums = sums_;
  std::size_t touching;
  const bool measure = record && !spheres;
  if (measure) loads_.assign(2 * n, 0.0);
  double* loads = measure ? loads_.data() : nullptr;
  if (!runParallel(n)) {
    sums.assign(6 * n, 0.0);
    touching = runFlags<true>(*this, p, nl, mt, dt, sums.data(), loads);
  } else {
    const std::size_t P3 = 3 * nl.pairs();  // per-pair results, summed per particle by accumulate()
    if (nl.force_.size() != P3) {
      nl.force_.resize(P3);
      nl.torque_first_.resize(P3);
      nl.torque_second_.resize(P3);
    }
    sums.resize(6 * n);  // accumulate() writes every particle's sums
    touching = runFlags<false>(*this, p, nl, mt, dt, sums.data(), loads);
    accumulate(p, nl, sums.data(), loads);
  }
#pragma omp parallel for schedule(static) if (runParallelLight(n))
  for (std::size_t i = 0; i < n; ++i) {
    const double* s = &sums[6 * i];
    p.fx[i] += s[0];
    p.fy[i] += s[1];
    p.fz[i] += s[2];
    p.tx[i] += s[3];
    p.ty[i] += s[4];
    p.tz[i] += s[5];
  }
  return touching;
}

}  // namespace needle::dem
