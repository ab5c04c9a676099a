// Small fixed-size vector and quaternion arithmetic for the DEM's inner loops (inline, no heap).
#pragma once
#include <cmath>

namespace needle::dem {

struct Vec3 {
  double x = 0, y = 0, z = 0;
  constexpr Vec3() = default;
  constexpr Vec3(double a, double b, double c) : x(a), y(b), z(c) {}
  Vec3& operator+=(const Vec3& o) { x += o.x; y += o.y; z += o.z; return *this; }
  Vec3& operator-=(const Vec3& o) { x -= o.x; y -= o.y; z -= o.z; return *this; }
  Vec3& operator*=(double s) { x *= s; y *= s; z *= s; return *this; }
};
inline Vec3 operator+(Vec3 a, const Vec3& b) { return a += b; }
inline Vec3 operator-(Vec3 a, const Vec3& b) { return a -= b; }
inline Vec3 operator-(const Vec3& a) { return {-a.x, -a.y, -a.z}; }
inline Vec3 operator*(double s, Vec3 a) { return a *= s; }
inline Vec3 operator*(Vec3 a, double s) { return a *= s; }
inline double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double norm2(const Vec3& a) { return dot(a, a); }
inline double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }

// Unit quaternion w + (x, y, z); rotates the body frame into the lab frame.
struct Quat {
  double w = 1, x = 0, y = 0, z = 0;
};
inline Quat operator*(const Quat& a, const Quat& b) {
  return {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
          a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}
inline Quat normalized(const Quat& q) {
  const double inv = 1.0 / std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
  return {q.w * inv, q.x * inv, q.y * inv, q.z * inv};
}
// The body +z axis in the lab frame: R(q) e_z.
inline Vec3 axisOf(const Quat& q) {
  return {2 * (q.x * q.z + q.w * q.y), 2 * (q.y * q.z - q.w * q.x), 1 - 2 * (q.x * q.x + q.y * q.y)};
}
inline Vec3 rotate(const Quat& q, const Vec3& v) {
  const Vec3 u{q.x, q.y, q.z};
  const Vec3 t = 2.0 * cross(u, v);
  return v + q.w * t + cross(u, t);
}
// The series of rotateBy below, for x² = |θ|²/4 < kTurnSeriesBound (|θ| < 0.02 rad): c = cos x,
// s = sin(x)/|θ| = (sin x / x) / 2. Also inlined by the vectorised first half (VelocityVerlet.cpp).
inline constexpr double kTurnSeriesBound = 1e-4;
[[gnu::always_inline]] inline void smallTurn(double x2, double& c, double& s) {
  c = 1 - x2 * (1.0 / 2 - x2 * (1.0 / 24 - x2 * (1.0 / 720)));
  s = 0.5 * (1 - x2 * (1.0 / 6 - x2 * (1.0 / 120 - x2 * (1.0 / 5040))));
}
// Rotation by the angle |θ| about θ/|θ| (exact exponential map), applied on the left:
// q' = (cos(|θ|/2), sin(|θ|/2) θ/|θ|) q. A time step turns a particle by far less than 0.02 rad,
// where the Taylor series of cos x and sin x / x in x = |θ|/2, to x⁶, are exact to double
// precision (the next terms are below x⁸/40320 < 3e-21) and need neither a root nor libm's
// sin and cos, which were most of a rod's integration step. The product of two unit quaternions,
// unit to round-off: Particles::setOrientation normalises what it stores.
inline Quat rotateBy(const Quat& q, const Vec3& theta) {
  const double x2 = 0.25 * dot(theta, theta);
  if (x2 == 0) return q;
  double c, s;  // cos x, and sin(x)/|θ| = (sin x / x) / 2
  if (x2 < kTurnSeriesBound) {
    smallTurn(x2, c, s);
  } else {
    const double a = norm(theta);
    c = std::cos(0.5 * a);
    s = std::sin(0.5 * a) / a;
  }
  return Quat{c, s * theta.x, s * theta.y, s * theta.z} * q;
}
// The quaternion that turns e_z into the unit vector a (shortest arc).
inline Quat fromAxis(const Vec3& a) {
  const Vec3 ez{0, 0, 1};
  const double c = dot(ez, a);
  if (c < -1 + 1e-15) return {0, 1, 0, 0};
  const Vec3 v = cross(ez, a);
  return normalized(Quat{1 + c, v.x, v.y, v.z});
}

}  // namespace needle::dem
