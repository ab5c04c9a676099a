// A breakable particle's planes in up to four runs of consecutive planes (segments), and the
// sums of its contacts per segment that the force kernels form for breakage's first stress
// bound (InternalLoads.cpp, mayBreak): with them the bound sees the contacts beyond a segment
// as resultants, whose forces cancel as they do in the true loads, and bounds only the
// contacts among the segment's own planes term by term.
#pragma once
#include <cmath>
#include <cstddef>

#include "dem/math/Vec3.hpp"

namespace needle::dem {

inline constexpr int kSegments = 4;
// Per segment: force (3), moment about the centre (3), Σ|F| (max(z − lo, 0) + R) and
// Σ|F| (max(hi − z, 0) + R), with z the contact's axial coordinate from the centre, lo and hi the
// segment's first and last plane and R the radius: what the bound adds for a contact among the
// segment's planes, from either side. Eight doubles, so that a particle's sums are 32 (a power
// of two: the vectorised bound loads them as a group).
inline constexpr std::size_t kSegmentStride = 8;
inline constexpr std::size_t kSegmentSums = kSegments * kSegmentStride;  // per particle

// Segment k holds planes first + (k·p … k·p + p − 1)·spacing (p per segment, the last segment
// fewer) and the contacts between the midpoints that bound those planes. The boundaries lie
// half a spacing from the nearest plane, so a contact that rounding puts on the wrong side of
// one has no plane between it and its segment: the segments' resultants are exactly the
// contacts beyond (or before) every plane of the other segments. Eight doubles (a power of
// two, as the sums: the vectorised bound reads them as a group).
struct PlaneSegments {
  double first = 0, spacing = 0, run = 0, inv_run = 0, last = 0;  // m, m, p·spacing, 1/run, m
  double radius = 0;  // m
  double count = 0;   // segments; 0: no planes (too short, or unbreakable)
  double planes = 0;  // how many planes

  // `planes` planes spaced `spacing` from `first` on, of a particle of radius R.
  static PlaneSegments of(double first, double spacing, int planes, double R) {
    PlaneSegments g;
    if (planes <= 0) return g;
    g.radius = R;
    g.planes = planes;
    const int per = (planes + kSegments - 1) / kSegments;
    g.first = first, g.spacing = spacing, g.run = per * spacing, g.inv_run = 1 / g.run;
    g.last = first + (planes - 1) * spacing;
    g.count = (planes + per - 1) / per;  // an integer, exact as a double
    return g;
  }
  // The segment holding a contact at axial coordinate z (as a double, for vectorised loops).
  // Written with ternaries, not std::min/max (references), so that it vectorises well.
  double segmentOf(double z) const {
    const double t = std::floor((z - first + 0.5 * spacing) * inv_run), top = count - 1;
    return t <= 0 ? 0.0 : t >= top ? top : t;
  }
  double firstPlane(double k) const { return first + k * run; }
  double lastPlane(double k) const {
    const double h = first + k * run + (run - spacing);
    return h < last ? h : last;
  }
  // A contact's two terms in segment k: |f| (max(z − lo, 0) + R) and |f| (max(hi − z, 0) + R),
  // with R the particle's radius (`radius`; the pair kernel passes its own copy).
  double beyondTerm(double k, double z, double fn, double R) const {
    const double d = z - firstPlane(k);
    return fn * ((d > 0 ? d : 0.0) + R);
  }
  double beforeTerm(double k, double z, double fn, double R) const {
    const double d = lastPlane(k) - z;
    return fn * ((d > 0 ? d : 0.0) + R);
  }

  // Adds a contact at axial coordinate z with force f, its moment m about the centre and |f|
  // to the particle's sums (kSegmentSums doubles). Nothing where the particle has no planes.
  void add(double* sums, double z, const Vec3& f, const Vec3& m, double fn) const {
    if (count == 0) return;
    const double k = segmentOf(z);
    addTerms(sums, k, f, m, beyondTerm(k, z, fn, radius), beforeTerm(k, z, fn, radius));
  }
  // The same for a contact at `point` (lab frame) with `force` on a particle at `centre` with
  // axis `axis`; returns the force's moment about the centre.
  Vec3 addAt(double* sums, const Vec3& centre, const Vec3& axis, const Vec3& point, const Vec3& force) const {
    const Vec3 arm = point - centre, m = cross(arm, force);
    add(sums, dot(arm, axis), force, m, norm(force));
    return m;
  }
  // The same with the segment and the terms formed already (the pair kernel forms them in its
  // vectorised loop).
  static void addTerms(double* sums, double k, const Vec3& f, const Vec3& m, double beyond, double before) {
    double* s = sums + kSegmentStride * static_cast<std::size_t>(k);
    s[0] += f.x, s[1] += f.y, s[2] += f.z, s[3] += m.x, s[4] += m.y, s[5] += m.z;
    s[6] += beyond;
    s[7] += before;
  }
};

}  // namespace needle::dem
