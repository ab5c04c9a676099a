// The contact law of paper Eqs. 1–2, algebraically LIGGGHTS 3.8 `hertz` + `tangential history`
// (bench/liggghts/README.md spells it out): Hertz normal force with the nonlinear damping that
// restores the input restitution coefficient, a Mindlin tangential spring on the accumulated
// displacement with damping, capped by Coulomb friction. The attractive tail of the normal
// force at the end of unloading is not clipped (LIGGGHTS `limitForce off`), so the restitution
// is exact at any impact speed. Flags are template parameters: an effect that is off costs no
// branch in the pair loop.
#pragma once
#include <cmath>
#include <vector>

#include "dem/contact/Materials.hpp"
#include "dem/math/Vec3.hpp"

namespace needle::dem {

struct ContactResult {
  Vec3 force;     // on the first body, N
  double normal;  // normal force (with damping), N
};

// The law's constants of every ordered pair of materials, in columns (entry a·M + b for
// materials a and b, as MaterialTable) so that vectorised loops gather them by index:
// kn = (4/3) Y*, kt = 8 G*, μ, 2 Y*, and the damping factor 2√(5/6) β. With the pair's R* and m*
// (from the two bodies, in the loop: no per-pair record to stream), Sn = 2Y*√(R*δ),
// St = 8G*√(R*δ), γn vn = −2√(5/6) β √(2Y* m*) (R*δ)^{1/4} vn, and γt likewise with 8G*.
struct LawColumns {
  std::vector<double> kn, kt, mu, twoY, damp;
  std::size_t materials = 0;
  void assign(const MaterialTable& mt) {
    constexpr double k56 = 1.8257418583505538;  // 2 sqrt(5/6)
    materials = mt.size();
    const std::size_t n = mt.pairs.size();
    kn.resize(n), kt.resize(n), mu.resize(n), twoY.resize(n), damp.resize(n);
    for (std::size_t c = 0; c < n; ++c) {
      const PairProperties& p = mt.pairs[c];
      kn[c] = 4.0 / 3.0 * p.Ystar, kt[c] = 8.0 * p.Gstar, mu[c] = p.mu, twoY[c] = 2.0 * p.Ystar, damp[c] = k56 * p.beta;
    }
  }
};
// The columns as plain pointers, for the lanes of a vectorised loop (copy it into a local before
// the loop: then the loop's stores cannot change the pointers, and GCC needs no alias check,
// which failed at run time and left the law scalar).
struct LawView {
  const double *kn, *kt, *mu, *twoY, *damp;
  std::size_t materials;
  explicit LawView(const LawColumns& c)
      : kn(c.kn.data()), kt(c.kt.data()), mu(c.mu.data()), twoY(c.twoY.data()), damp(c.damp.data()), materials(c.materials) {}
};

// R* = R_i R_j / (R_i + R_j), m* = m_i m_j / (m_i + m_j), as the paper defines them.
[[gnu::always_inline]] inline double reduced(double a, double b) { return a * b / (a + b); }

// The law for material pair c with the pair's R* and m* (m* is read only with damping). Written
// on scalar components, with sliding or sticking a selection rather than a branch, so that the
// batched contact loops that inline it vectorise (OpenMP simd lanes cannot hold structs). It is
// hertzMindlin below with the roots grouped as above, so the two agree to round-off.
template <bool kFriction, bool kDamping>
[[gnu::always_inline]] inline double hertzMindlinLanes(const LawView& law, std::size_t c, double Rstar, double mstar, double nx,
                                                       double ny, double nz, double delta, double vx, double vy, double vz,
                                                       double& ex, double& ey, double& ez, double dt, double& fx, double& fy,
                                                       double& fz) {
  const double sqrtRd = std::sqrt(Rstar * delta);
  const double quart = kDamping ? std::sqrt(sqrtRd) : 0.0;
  const double vn = vx * nx + vy * ny + vz * nz;
  double Fn = law.kn[c] * sqrtRd * delta;
  if constexpr (kDamping) Fn += law.damp[c] * std::sqrt(law.twoY[c] * mstar) * quart * vn;
  fx = nx * Fn, fy = ny * Fn, fz = nz * Fn;
  if constexpr (kFriction) {
    const double tx = vx - nx * vn, ty = vy - ny * vn, tz = vz - nz * vn;  // tangential velocity
    ex = ex + tx * dt, ey = ey + ty * dt, ez = ez + tz * dt;
    const double en = ex * nx + ey * ny + ez * nz;
    ex = ex - nx * en, ey = ey - ny * en, ez = ez - nz * en;
    const double kt = law.kt[c] * sqrtRd;
    const double gx = ex * -kt, gy = ey * -kt, gz = ez * -kt;  // the spring force −kt ξ
    const double Ft2 = gx * gx + gy * gy + gz * gz, cap = law.mu[c] * std::abs(Fn);
    const bool slide = Ft2 > cap * cap;  // then the spring is capped at μ|Fn|, and its length with it
    const double scale = cap / std::sqrt(slide ? Ft2 : 1.0), back = -1.0 / kt;
    const double ctq = kDamping ? law.damp[c] * std::sqrt(law.kt[c] * mstar) * quart : 0.0;
    const double cx = gx * scale, cy = gy * scale, cz = gz * scale;
    ex = slide ? cx * back : ex, ey = slide ? cy * back : ey, ez = slide ? cz * back : ez;
    fx += slide ? cx : (kDamping ? gx + tx * ctq : gx);
    fy += slide ? cy : (kDamping ? gy + ty * ctq : gy);
    fz += slide ? cz : (kDamping ? gz + tz * ctq : gz);
  }
  return Fn;
}

// The law of one contact with the material pair's properties, on scalar components in the
// order of operations of hertzMindlin below (which calls it), so that a loop the compiler
// vectorises over many contacts (the plane walls' near particles, PlaneContacts) gives the same
// bits as one contact at a time: the DEM is built without fused multiply-adds. Sliding or
// sticking is a selection, not a branch. n: unit normal from the second body to the first;
// delta > 0: overlap; v: velocity of the first body's contact point relative to the second's;
// e: tangential spring (updated); f: force on the first body. Returns the normal force (with
// damping).
template <bool kFriction, bool kDamping>
[[gnu::always_inline]] inline double hertzMindlinComponents(double Ystar, double Gstar, double mu, double beta, double nx,
                                                            double ny, double nz, double delta, double vx, double vy,
                                                            double vz, double Rstar, double mstar, double& ex, double& ey,
                                                            double& ez, double dt, double& fx, double& fy, double& fz) {
  constexpr double k56 = 1.8257418583505538;  // 2 sqrt(5/6)
  const double sqrtRd = std::sqrt(Rstar * delta);
  const double vn = vx * nx + vy * ny + vz * nz;
  double Fn = (4.0 / 3.0) * Ystar * sqrtRd * delta;
  if constexpr (kDamping) Fn += k56 * beta * std::sqrt(2.0 * Ystar * sqrtRd * mstar) * vn;  // −γn vn, γn = −2√(5/6)β√(Sn m*)
  fx = nx * Fn, fy = ny * Fn, fz = nz * Fn;
  if constexpr (kFriction) {
    const double tx = vx - nx * vn, ty = vy - ny * vn, tz = vz - nz * vn;  // tangential velocity
    ex = ex + tx * dt, ey = ey + ty * dt, ez = ez + tz * dt;
    const double en = ex * nx + ey * ny + ez * nz;
    ex = ex - nx * en, ey = ey - ny * en, ez = ez - nz * en;
    const double kt = 8.0 * Gstar * sqrtRd;
    double gx = ex * -kt, gy = ey * -kt, gz = ez * -kt;  // the spring force −kt ξ
    const double Ft2 = gx * gx + gy * gy + gz * gz, cap = mu * std::abs(Fn);
    const bool slide = Ft2 > cap * cap;  // then the spring is capped at μ|Fn|, and its length with it
    const double scale = cap / std::sqrt(slide ? Ft2 : 1.0), back = -1.0 / kt;
    const double cx = gx * scale, cy = gy * scale, cz = gz * scale;
    ex = slide ? cx * back : ex, ey = slide ? cy * back : ey, ez = slide ? cz * back : ez;
    if constexpr (kDamping) {
      const double ct = k56 * beta * std::sqrt(kt * mstar);  // −γt
      gx = gx + tx * ct, gy = gy + ty * ct, gz = gz + tz * ct;
    }
    fx = fx + (slide ? cx : gx), fy = fy + (slide ? cy : gy), fz = fz + (slide ? cz : gz);
  }
  return Fn;
}

template <bool kFriction, bool kDamping>
inline ContactResult hertzMindlin(const PairProperties& p, const Vec3& n, double delta, const Vec3& v, double Rstar,
                                  double mstar, Vec3& xi, double dt) {
  ContactResult r;
  r.normal = hertzMindlinComponents<kFriction, kDamping>(p.Ystar, p.Gstar, p.mu, p.beta, n.x, n.y, n.z, delta, v.x, v.y, v.z,
                                                         Rstar, mstar, xi.x, xi.y, xi.z, dt, r.force.x, r.force.y, r.force.z);
  return r;
}

}  // namespace needle::dem
