// Closest points of two line segments, robust for parallel, crossing, coincident and
// zero-length segments (Ericson, Real-Time Collision Detection, 2005, §5.1.9; the same clamped
// solution as Lumelsky 1985 and Eberly's DistSegmentSegment). Segments are centre ± h·axis with
// unit axes, as a spherocylinder's core; a sphere is h = 0.
#pragma once
#include <algorithm>

#include "dem/math/Vec3.hpp"

namespace needle::dem {

struct SegmentPair {
  double s, t;  // parameters along the first and second axis, |s| <= h1, |t| <= h2
  Vec3 p1, p2;  // the closest points
};

inline SegmentPair closestPoints(const Vec3& c1, const Vec3& a1, double h1, const Vec3& c2, const Vec3& a2, double h2) {
  const Vec3 r = c1 - c2;
  const double b = dot(a1, a2), d = dot(a1, r), e = dot(a2, r);
  const double det = 1.0 - b * b;  // |a1| = |a2| = 1
  double s;
  // Non-parallel: the unclamped minimiser; (nearly) parallel: start from the middle of the
  // first segment's overlap with the second's projection, which varies continuously.
  if (det > 1e-12) {
    s = std::clamp((b * e - d) / det, -h1, h1);
  } else {
    // Segment 2 projects onto axis 1 as s in [−d − h2|b|, −d + h2|b|].
    const double lo = std::max(-h1, -d - h2 * std::abs(b)), hi = std::min(h1, -d + h2 * std::abs(b));
    s = lo <= hi ? 0.5 * (lo + hi) : (-d + h2 * std::abs(b) < -h1 ? -h1 : h1);
  }
  double t = std::clamp(b * s + e, -h2, h2);
  s = std::clamp(b * t - d, -h1, h1);
  return {s, t, c1 + s * a1, c2 + t * a2};
}

// The point of the segment c ± h·a closest to p; returns its parameter.
inline double closestOnSegment(const Vec3& c, const Vec3& a, double h, const Vec3& p) {
  return std::clamp(dot(p - c, a), -h, h);
}

}  // namespace needle::dem
