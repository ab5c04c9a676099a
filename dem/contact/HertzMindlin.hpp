// The contact law of paper Eqs. 1–2, algebraically LIGGGHTS 3.8 `hertz` + `tangential history`
// (bench/liggghts/README.md spells it out): Hertz normal force with the nonlinear damping that
// restores the input restitution coefficient, a Mindlin tangential spring on the accumulated
// displacement with damping, capped by Coulomb friction. The attractive tail of the normal
// force at the end of unloading is not clipped (LIGGGHTS `limitForce off`), so the restitution
// is exact at any impact speed. Flags are template parameters: an effect that is off costs no
// branch in the pair loop.
#pragma once
#include <cmath>

#include "dem/contact/Materials.hpp"
#include "dem/math/Vec3.hpp"

namespace needle::dem {

struct ContactResult {
  Vec3 force;     // on the first body, N
  double normal;  // normal force (with damping), N
};

// What the law needs of a pair that does not change while they touch: R*, and the damping
// prefactors 2√(5/6) β √(2Y* m*) and 2√(5/6) β √(8G* m*), so that γ√... costs one root per step.
struct ContactConstants {
  double Rstar, cn, ct;  // R*, and the damping prefactors
  double kn, kt, mu;     // (4/3) Y*, 8 G*, μ: kept with the pair so the loop reads one record
};

inline ContactConstants contactConstants(const PairProperties& p, double Rstar, double mstar) {
  constexpr double k56 = 1.8257418583505538;  // 2 sqrt(5/6)
  return {Rstar, k56 * p.beta * std::sqrt(2.0 * p.Ystar * mstar), k56 * p.beta * std::sqrt(8.0 * p.Gstar * mstar),
          4.0 / 3.0 * p.Ystar, 8.0 * p.Gstar, p.mu};
}

// The same law with the pair constants precomputed: Sn = 2Y*√(R*δ), St = 8G*√(R*δ), so
// γn vn = −cn (R*δ)^{1/4} vn and γt vt = −ct (R*δ)^{1/4} vt. Written on scalar components, with
// sliding or sticking a selection rather than a branch, so that the batched contact loops that
// inline it vectorise (OpenMP simd lanes cannot hold structs); the operations are those of the
// vector form, so the forces are the same bit for bit.
template <bool kFriction, bool kDamping>
[[gnu::always_inline]] inline double hertzMindlinLanes(const ContactConstants& k, double nx, double ny, double nz, double delta,
                                                       double vx, double vy, double vz, double& ex, double& ey, double& ez,
                                                       double dt, double& fx, double& fy, double& fz) {
  const double sqrtRd = std::sqrt(k.Rstar * delta);
  const double quart = kDamping ? std::sqrt(sqrtRd) : 0.0;
  const double vn = vx * nx + vy * ny + vz * nz;
  double Fn = k.kn * sqrtRd * delta;
  if constexpr (kDamping) Fn += k.cn * quart * vn;
  fx = nx * Fn, fy = ny * Fn, fz = nz * Fn;
  if constexpr (kFriction) {
    const double tx = vx - nx * vn, ty = vy - ny * vn, tz = vz - nz * vn;  // tangential velocity
    ex = ex + tx * dt, ey = ey + ty * dt, ez = ez + tz * dt;
    const double en = ex * nx + ey * ny + ez * nz;
    ex = ex - nx * en, ey = ey - ny * en, ez = ez - nz * en;
    const double kt = k.kt * sqrtRd;
    const double gx = ex * -kt, gy = ey * -kt, gz = ez * -kt;  // the spring force −kt ξ
    const double Ft2 = gx * gx + gy * gy + gz * gz, cap = k.mu * std::abs(Fn);
    const bool slide = Ft2 > cap * cap;  // then the spring is capped at μ|Fn|, and its length with it
    const double scale = cap / std::sqrt(slide ? Ft2 : 1.0), back = -1.0 / kt, ctq = k.ct * quart;
    const double cx = gx * scale, cy = gy * scale, cz = gz * scale;
    ex = slide ? cx * back : ex, ey = slide ? cy * back : ey, ez = slide ? cz * back : ez;
    fx += slide ? cx : (kDamping ? gx + tx * ctq : gx);
    fy += slide ? cy : (kDamping ? gy + ty * ctq : gy);
    fz += slide ? cz : (kDamping ? gz + tz * ctq : gz);
  }
  return Fn;
}

template <bool kFriction, bool kDamping>
inline ContactResult hertzMindlinFast(const ContactConstants& k, const Vec3& n, double delta, const Vec3& v, Vec3& xi,
                                      double dt) {
  ContactResult r;
  r.normal = hertzMindlinLanes<kFriction, kDamping>(k, n.x, n.y, n.z, delta, v.x, v.y, v.z, xi.x, xi.y, xi.z, dt, r.force.x,
                                                    r.force.y, r.force.z);
  return r;
}

// n: unit normal from the second body to the first; delta > 0: overlap; v: velocity of the
// first body's contact point relative to the second's; xi: tangential spring (updated).
template <bool kFriction, bool kDamping>
inline ContactResult hertzMindlin(const PairProperties& p, const Vec3& n, double delta, const Vec3& v, double Rstar,
                                  double mstar, Vec3& xi, double dt) {
  constexpr double k56 = 1.8257418583505538;  // 2 sqrt(5/6)
  const double sqrtRd = std::sqrt(Rstar * delta);
  const double vn = dot(v, n);
  double Fn = (4.0 / 3.0) * p.Ystar * sqrtRd * delta;
  if constexpr (kDamping) Fn += k56 * p.beta * std::sqrt(2.0 * p.Ystar * sqrtRd * mstar) * vn;  // −γn vn, γn = −2√(5/6)β√(Sn m*)
  Vec3 F = Fn * n;
  if constexpr (kFriction) {
    const Vec3 vt = v - vn * n;
    xi += dt * vt;
    xi -= dot(xi, n) * n;
    const double kt = 8.0 * p.Gstar * sqrtRd;
    Vec3 Ft = -kt * xi;
    const double Ft2 = norm2(Ft), cap = p.mu * std::abs(Fn);
    if (Ft2 > cap * cap) {
      Ft *= cap / std::sqrt(Ft2);
      xi = (-1.0 / kt) * Ft;
    } else if constexpr (kDamping) {
      Ft += k56 * p.beta * std::sqrt(kt * mstar) * vt;  // −γt vt
    }
    F += Ft;
  }
  return {F, Fn};
}

}  // namespace needle::dem
