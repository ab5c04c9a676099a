// Internal loads of a spherocylinder at imaginary planes along its axis (paper §3.2, after Hua
// et al. 2015): Newton–Euler on the piece beyond each plane — its contact forces, its weight,
// and its inertia from the particle's acceleration, angular velocity and angular acceleration —
// gives the force and moment the rest of the particle exerts across the plane, decomposed into
// the normal force N (tension > 0), shear V, bending moment M and twisting moment T, and the
// stresses σ = N/A + M R/I and τ = 4|V|/(3A) + |T| R/I_p (Eqs. 3–4).
#pragma once
#include <cstdint>
#include <numbers>
#include <span>
#include <utility>
#include <vector>

#include "dem/contact/PlaneSegments.hpp"
#include "dem/math/Vec3.hpp"

namespace needle::dem {

// The piece of a capsule of radius R and core half-length h beyond the plane at axial
// coordinate s (towards +axis), s in [−h, h]: its mass, first moment m·(ζ_cm − s) and
// transverse inertia about the plane centre, and its axial inertia. Moments about the plane,
// not the centre of mass, keep these polynomials in s (no division per plane).
struct Piece {
  double mass, first_moment, I_axial, I_plane;  // kg, kg m, kg m², kg m²
};
// Inline: the first stress bound's vectorised loop (mayBreak) evaluates it for every segment.
inline Piece pieceBeyond(double R, double h, double rho, double s) {
  const double pi = std::numbers::pi;
  const double lc = h - s;  // cylinder part of the piece
  const double mc = rho * pi * R * R * lc, mh = rho * 2.0 / 3.0 * pi * R * R * R;
  Piece p;
  p.mass = mc + mh;
  p.first_moment = mc * lc / 2 + mh * (lc + 3.0 * R / 8.0);  // hemisphere CM 3R/8 beyond its base
  p.I_axial = mc * R * R / 2 + mh * 2.0 / 5.0 * R * R;
  // Cylinder about an end diameter: m (l²/3 + R²/4); hemisphere about its base diameter 2/5 m R²,
  // moved to the plane through its CM (parallel axes).
  p.I_plane = mc * (lc * lc / 3 + R * R / 4) + mh * (2.0 / 5.0 * R * R + lc * lc + 3.0 / 4.0 * R * lc);
  return p;
}

struct AxialContact {
  Vec3 point, force;  // lab frame; force on this particle
};

struct RigidState {
  Vec3 centre, axis, omega, gravity;
  double radius, half, density;
};

struct PlaneLoad {
  double s;         // plane position along the axis from the centre, m
  double N, V, M, T;  // N, |V|, |M|, |T| (N > 0 in tension), N and N m
  double sigma, tau;  // Pa
  Vec3 force, moment;  // on the + piece from the − piece, N and N m about the plane centre
};

// Loads at the planes `s` (ascending) from the + side, or from the − side when `minus_side`
// (then force and moment are those on the − piece; equal and opposite in exact arithmetic).
// The particle's acceleration and angular acceleration are formed from the same contacts and
// gravity, so the two sides agree to round-off. One sweep from the far tip inwards adds each
// contact once, so the cost is O(planes + contacts log contacts), not their product.
// `out` must hold planes.size() loads; `scratch` is reordered work space (sized to contacts).
void internalLoads(const RigidState& st, std::span<const AxialContact> contacts, std::span<const double> planes,
                   bool minus_side, std::span<PlaneLoad> out, std::vector<std::pair<double, std::uint32_t>>& scratch);
std::vector<PlaneLoad> internalLoads(const RigidState& st, const std::vector<AxialContact>& contacts,
                                     const std::vector<double>& planes, bool minus_side = false);

// A particle's contacts as the force kernels sum them (the pair kernel and the walls): the
// resultant force and moment about the centre, which give its motion, and the sums by segment
// of its planes, which give the first stress bound (PlaneSegments).
struct ContactResultant {
  Vec3 force, moment;
};
struct ContactSummary {
  ContactResultant resultant;
  double by_segment[kSegmentSums] = {};
  void add(const RigidState& st, const PlaneSegments& g, const AxialContact& c);
};
// True when no plane of the particle can reach the tensile or shear strength by the first
// bound: the particle need not be looked at.
bool ruledOut(const RigidState& st, const PlaneSegments& g, const ContactSummary& contacts, double tensile, double shear);

inline constexpr std::size_t kResultantStride = 8;  // force, moment, two unused (a power of two, for the vectorised loop)
// ruledOut for many particles at once, in one vectorised loop (it runs for every breakable
// particle every step), from columns: one entry per particle unless said otherwise.
struct BoundInputs {
  std::size_t n = 0;
  const double *ax, *ay, *az, *wx, *wy, *wz;  // axis, angular velocity
  const double *radius, *half;                // R, core half-length, m
  const PlaneSegments* segments;              // its planes (count 0: none)
  const double* resultant;   // n × kResultantStride: force, moment about the centre
  const double* by_segment;  // n × kSegmentSums (PlaneSegments::add)
  // Per particle, from its material (a 32-bit material index in the loop made GCC run it 16
  // lanes wide, and 8 lanes of doubles are cheaper): density, tensile strength (≤ 0:
  // unbreakable), shear strength.
  const double *density, *tensile, *shear;
};
// out[i] = 1 where particle i may break and so needs its contacts listed, 0 where it is ruled
// out (or has no planes, or is unbreakable).
void mayBreak(const BoundInputs& in, std::uint64_t* out);

// The plane where max(σ/σ_t, τ/τ_s) is largest, if that exceeds 1 (plane −1 otherwise): the
// break test run every step. A bound from the contacts one by one settles most particles;
// for the rest the loads of internalLoads are formed at every plane, with the contacts put
// in buckets between planes (O(contacts + planes), no sort) and the stresses of all planes in
// one vectorised loop.
struct BreakTestWork {  // strongestPlane's work space, reused between calls
  std::vector<Vec3> buckets;
  std::vector<double> columns;
};
struct StrongestPlane {
  int plane = -1;
  double ratio = 1.0, sigma = 0, tau = 0;
  int mode = 0;  // 1: tensile, 2: shear
  bool bounded = false;  // ruled out by a bound on its loads, no plane visited
  // The paper's section 3.2 counts breaks where more than one plane is over strength (< 1 %):
  // the planes over strength, and the runs of neighbouring ones among them (separate places).
  int planes_over = 0, places_over = 0;
};
// With `resultant` (the same contacts summed by the force kernels) the particle's motion is
// taken from it instead of being summed again from the contacts.
StrongestPlane strongestPlane(const RigidState& st, std::span<const AxialContact> contacts, std::span<const double> planes,
                              double tensile, double shear, BreakTestWork& work,
                              const ContactResultant* resultant = nullptr);

// Planes spaced `spacing` apart, symmetric about the centre, where both daughters would be at
// least a sphere (cut at least 2R from either tip): empty when the particle is too short.
std::vector<double> breakagePlanes(double radius, double half, double spacing);
// How many: the planes are s_k = (k − (n−1)/2)·spacing, k = 0 … n−1.
int breakagePlaneCount(double radius, double half, double spacing);
// The same planes written into `out` (cleared first), without allocating once it has grown.
void breakagePlanes(double radius, double half, double spacing, std::vector<double>& out);
// The same planes in segments, for the force kernels' sums.
PlaneSegments planeSegments(double radius, double half, double spacing);

}  // namespace needle::dem
