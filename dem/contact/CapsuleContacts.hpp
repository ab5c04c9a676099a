// Where two spherocylinders touch: the single closest-point contact (slot 0) and, for nearly
// parallel rods, the two contacts at the ends of their overlap (slots 1, 2), with the weights
// that blend them (PairForces.cpp explains the blend). Shared by the force kernel and by
// breakage, which needs the overlaps of newborn contacts.
#pragma once
#include <algorithm>
#include <cmath>

#include "dem/geometry/SegmentDistance.hpp"
#include "dem/math/Vec3.hpp"

namespace needle::dem {

double parallelBlend(double sin_angle);

// The blend is zero from 6° on: capsuleSlots skips its root where sin² is clearly beyond sin² 6°
// (the margin covers the rounding of the root, so the result is the same).
constexpr double kSin6Squared = 0.10452846326765347 * 0.10452846326765347 * (1 + 1e-12);

struct ContactSlots {
  Vec3 a[3], b[3];       // axis points on the first and the second rod
  double delta[3] = {0, 0, 0};  // overlaps (<= 0: apart)
  double weight[3] = {0, 0, 0};
};

// The slots, given the closest points of the two cores (closestPoints) and their overlap
// Ri + Rj − |p1 − p2|.
inline ContactSlots capsuleSlots(const Vec3& ci, const Vec3& ai, double hi, double Ri, const Vec3& cj, const Vec3& aj,
                                 double hj, double Rj, const SegmentPair& sc, double overlap) {
  ContactSlots c;
  c.a[0] = sc.p1;
  c.b[0] = sc.p2;
  c.delta[0] = overlap;
  const double b = dot(ai, aj), sin2 = 1 - b * b;
  double w = (hi > 0 && hj > 0 && c.delta[0] > 0 && !(sin2 > kSin6Squared)) ? parallelBlend(std::sqrt(std::max(0.0, sin2))) : 0.0;
  double elastic[2] = {0, 0}, sum = 0;
  if (w > 0) {
    const double t0 = dot(ci + hi * ai - cj, aj), t1 = dot(ci - hi * ai - cj, aj);
    const double u0 = std::max(-hj, std::min(t0, t1)), u1 = std::min(hj, std::max(t0, t1));
    if (u0 <= u1) {
      for (int e = 0; e < 2; ++e) {
        c.b[1 + e] = cj + (e == 0 ? u0 : u1) * aj;
        c.a[1 + e] = ci + closestOnSegment(ci, ai, hi, c.b[1 + e]) * ai;
        c.delta[1 + e] = Ri + Rj - norm(c.a[1 + e] - c.b[1 + e]);
        elastic[e] = c.delta[1 + e] > 0 ? c.delta[1 + e] * std::sqrt(c.delta[1 + e]) : 0.0;
      }
      sum = elastic[0] + elastic[1];
    }
    w *= std::min(1.0, sum / (c.delta[0] * std::sqrt(c.delta[0])));
  }
  c.weight[0] = 1 - w;
  if (w > 0)
    for (int e = 0; e < 2; ++e) c.weight[1 + e] = w * elastic[e] / sum;
  return c;
}

inline ContactSlots capsuleSlots(const Vec3& ci, const Vec3& ai, double hi, double Ri, const Vec3& cj, const Vec3& aj,
                                 double hj, double Rj) {
  const SegmentPair sc = closestPoints(ci, ai, hi, cj, aj, hj);
  return capsuleSlots(ci, ai, hi, Ri, cj, aj, hj, Rj, sc, Ri + Rj - norm(sc.p1 - sc.p2));
}

}  // namespace needle::dem
