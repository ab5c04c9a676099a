// See PairForces.hpp.
#include "dem/sim/Parallel.hpp"
#include "dem/contact/PairForces.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>

#include "dem/contact/HertzMindlin.hpp"
#include "dem/geometry/SegmentDistance.hpp"

namespace needle::dem {

double parallelBlend(double sin_angle) {
  constexpr double s1 = 0.034899496702500969, s2 = 0.10452846326765347;  // sin 2°, sin 6°
  const double t = std::clamp((s2 - sin_angle) / (s2 - s1), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

namespace {

// Where a pair's result goes: straight into per-particle sums (one thread, pairs visited in
// order), or into the pair's slot for accumulate() to sum per particle (several threads).
template <bool kDirect>
struct Sink {
  NeighborList& nl;
  double* sums;  // particles × 6 (direct only)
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

template <bool kFriction, bool kDamping, bool kDirect>
std::size_t sphereKernel(Particles& p, NeighborList& nl, const MaterialTable&, double dt, double* sums) {
  const std::size_t n = p.size();
  std::size_t touching = 0;
  Sink<kDirect> sink{nl, sums};
  // Particle by particle over its pairs (sorted by first particle): i's state is read once.
#pragma omp parallel for schedule(dynamic, 64) reduction(+ : touching) if (!kDirect)
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t k0 = nl.first_start_[i], k1 = nl.first_start_[i + 1];
    if (k0 == k1) continue;
    const Vec3 xi_c{p.x[i], p.y[i], p.z[i]}, vi = p.velocity(i), wi = p.omega(i);
    const double Ri = p.radius[i];
    for (std::uint32_t k = k0; k < k1; ++k) {
      const std::uint32_t j = nl.second_[k];
      const Vec3 d{xi_c.x - p.x[j], xi_c.y - p.y[j], xi_c.z - p.z[j]};
      const double r2 = norm2(d), Rs = Ri + p.radius[j];
      Vec3* xi = reinterpret_cast<Vec3*>(&nl.xi_[3 * k]);
      if (r2 >= Rs * Rs) {
        if (nl.touching_[k]) {
          *xi = Vec3{};
          nl.touching_[k] = 0;
        }
        continue;
      }
      const double r = std::sqrt(r2), delta = Rs - r;
      const Vec3 nrm = (1.0 / r) * d;
      const double ci = Ri - 0.5 * delta, cj = p.radius[j] - 0.5 * delta;
      const Vec3 v = vi - p.velocity(j) - cross(ci * wi + cj * p.omega(j), nrm);
      const ContactResult c = hertzMindlinFast<kFriction, kDamping>(nl.constants_[k], nrm, delta, v, *xi, dt);
      const Vec3 nxF = cross(nrm, c.force);
      sink.put(k, static_cast<std::uint32_t>(i), j, c.force, -ci * nxF, -cj * nxF);
      nl.touching_[k] = 1;
      ++touching;
    }
  }
  return touching;
}

// One contact between axis points a (on i) and b (on j), weight w; adds to F and torques.
template <bool kFriction, bool kDamping>
inline bool capsuleContact(const Particles& p, std::uint32_t i, std::uint32_t j, const Vec3& a, const Vec3& b,
                           const ContactConstants& kc, double w, Vec3& xi, double dt, Vec3& F, Vec3& ti, Vec3& tj) {
  const double Ri = p.radius[i], Rj = p.radius[j];
  const Vec3 d = a - b;
  const double dist = norm(d);
  const double delta = Ri + Rj - dist;
  if (delta <= 0) {
    xi = Vec3{};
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
  return true;
}

template <bool kFriction, bool kDamping, bool kDirect>
std::size_t capsuleKernel(Particles& p, NeighborList& nl, const MaterialTable&, double dt, double* sums) {
  const std::size_t P = nl.pairs();
  std::size_t touching = 0;
  Sink<kDirect> sink{nl, sums};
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
        nl.touching_[k] = 0;
      }
      continue;
    }
    const ContactConstants& kc = nl.constants_[k];
    Vec3 F, ti, tj;
    int active = 0;
    // Nearly parallel rods of real length: two contacts at the ends of their overlap, sharing
    // the force by their elastic parts, blended with the single closest-point contact. The
    // blend weight w(angle) is scaled down by how much the ends overlap compared with the
    // closest point (min(1, Σ δ_end^{3/2} / δ_closest^{3/2})), so the two-point model fades in
    // as the ends come into contact: force and torque change continuously in every direction.
    const SegmentPair sc = closestPoints(ci, ai, hi, cj, aj, hj);
    const double d_single = Ri + Rj - norm(sc.p1 - sc.p2);
    const double b = dot(ai, aj);
    double w = (hi > 0 && hj > 0 && d_single > 0) ? parallelBlend(std::sqrt(std::max(0.0, 1 - b * b))) : 0.0;
    Vec3 pts[2], q[2];
    double elastic[2] = {0, 0}, sum = 0;
    if (w > 0) {
      const double t0 = dot(ci + hi * ai - cj, aj), t1 = dot(ci - hi * ai - cj, aj);
      const double u0 = std::max(-hj, std::min(t0, t1)), u1 = std::min(hj, std::max(t0, t1));
      if (u0 <= u1) {
        q[0] = cj + u0 * aj;
        q[1] = cj + u1 * aj;
        for (int e = 0; e < 2; ++e) {
          pts[e] = ci + closestOnSegment(ci, ai, hi, q[e]) * ai;
          const double dlt = Ri + Rj - norm(pts[e] - q[e]);
          elastic[e] = dlt > 0 ? dlt * std::sqrt(dlt) : 0.0;
        }
        sum = elastic[0] + elastic[1];
      }
      w *= std::min(1.0, sum / (d_single * std::sqrt(d_single)));
    }
    if (w > 0) {
      for (int e = 0; e < 2; ++e) {
        if (elastic[e] > 0)
          active += capsuleContact<kFriction, kDamping>(p, i, j, pts[e], q[e], kc, w * elastic[e] / sum, xi[1 + e], dt, F, ti, tj);
        else
          xi[1 + e] = Vec3{};
      }
    } else {
      xi[1] = xi[2] = Vec3{};
    }
    if (w < 1) {
      active += capsuleContact<kFriction, kDamping>(p, i, j, sc.p1, sc.p2, kc, 1 - w, xi[0], dt, F, ti, tj);
    } else {
      xi[0] = Vec3{};
    }
    nl.touching_[k] = static_cast<std::uint8_t>(active);
    if (active) {
      sink.put(k, i, j, F, ti, tj);
      ++touching;
    }
  }
  return touching;
}

// Two-pass mode: each particle sums its touching pairs in list order.
void accumulate(Particles& p, const NeighborList& nl, double* sums) {
  const std::size_t n = p.size();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    double* s = sums + 6 * i;
    for (std::uint32_t e = nl.start_[i]; e < nl.start_[i + 1]; ++e) {
      const std::uint32_t code = nl.incidence_[e], k = code >> 1;
      if (!nl.touching_[k]) continue;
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
std::size_t run(bool spheres, Particles& p, NeighborList& nl, const MaterialTable& mt, double dt, double* sums) {
  return spheres ? sphereKernel<kF, kD, kDirect>(p, nl, mt, dt, sums) : capsuleKernel<kF, kD, kDirect>(p, nl, mt, dt, sums);
}

template <bool kDirect>
std::size_t runFlags(const PairKernel& K, Particles& p, NeighborList& nl, const MaterialTable& mt, double dt, double* sums) {
  if (K.friction)
    return K.damping ? run<true, true, kDirect>(K.spheres, p, nl, mt, dt, sums)
                     : run<true, false, kDirect>(K.spheres, p, nl, mt, dt, sums);
  return K.damping ? run<false, true, kDirect>(K.spheres, p, nl, mt, dt, sums)
                   : run<false, false, kDirect>(K.spheres, p, nl, mt, dt, sums);
}

}  // namespace

std::size_t PairKernel::apply(Particles& p, NeighborList& nl, const MaterialTable& mt, double dt) const {
  const std::size_t n = p.size();
  std::vector<double>& sums = sums_;
  sums.assign(6 * n, 0.0);
  std::size_t touching;
  if (!runParallel(n)) {
    touching = runFlags<true>(*this, p, nl, mt, dt, sums.data());
  } else {
    touching = runFlags<false>(*this, p, nl, mt, dt, sums.data());
    accumulate(p, nl, sums.data());
  }
#pragma omp parallel for schedule(static) if (runParallel(n))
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
