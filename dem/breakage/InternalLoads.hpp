// Internal loads of a spherocylinder at imaginary planes along its axis (paper §3.2, after Hua
// et al. 2015): Newton–Euler on the piece beyond each plane — its contact forces, its weight,
// and its inertia from the particle's acceleration, angular velocity and angular acceleration —
// gives the force and moment the rest of the particle exerts across the plane, decomposed into
// the normal force N (tension > 0), shear V, bending moment M and twisting moment T, and the
// stresses σ = N/A + M R/I and τ = 4|V|/(3A) + |T| R/I_p (Eqs. 3–4).
#pragma once
#include <vector>

#include "dem/math/Vec3.hpp"

namespace needle::dem {

// A piece of a capsule of radius R and core half-length h: the part beyond the plane at axial
// coordinate s (towards +axis), s in [−h, h].
struct Piece {
  double mass, zeta_cm, I_axial, I_transverse;  // kg, m from the particle centre along the axis, kg m² about its CM
};
Piece pieceBeyond(double R, double h, double density, double s);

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

// Loads at the planes `s` (any order) from the + side, or from the − side when `minus_side`
// (then force and moment are those on the − piece; equal and opposite in exact arithmetic).
// The particle's acceleration and angular acceleration are formed from the same contacts and
// gravity, so the two sides agree to round-off.
std::vector<PlaneLoad> internalLoads(const RigidState& st, const std::vector<AxialContact>& contacts,
                                     const std::vector<double>& planes, bool minus_side = false);

// Planes spaced `spacing` apart, symmetric about the centre, where both daughters would be at
// least a sphere (cut at least 2R from either tip): empty when the particle is too short.
std::vector<double> breakagePlanes(double radius, double half, double spacing);

}  // namespace needle::dem
