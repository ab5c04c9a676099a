// Spherocylinders in structure-of-arrays storage: a core segment centre ± h·axis (h = (L − 2R)/2)
// swept by a sphere of radius R; L is the tip-to-tip length and a sphere is L = 2R. Mass and
// inertia from the exact capsule geometry (CapsuleMass).
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "dem/checkpoint/Archive.hpp"
#include "dem/math/Vec3.hpp"
#include "dem/math/Capacity.hpp"
#include "dem/math/StaggeredColumns.hpp"
#include "dem/parallel/ThreadRanges.hpp"

namespace needle::dem {

struct CapsuleMass {
  double volume, mass, axial, transverse;  // m³, kg, kg m² about the centre
};
// Cylinder of length l = L − 2R plus two hemispheres: I_axial = m_c R²/2 + 2·(2/5) m_h R²,
// I_transverse = m_c (l²/12 + R²/4) + 2 m_h (2R²/5 + l²/4 + 3lR/8) (hemisphere centroid 3R/8 from
// its flat face, parallel-axis theorem).
CapsuleMass capsuleMass(double radius, double length, double density);

// ω = I⁻¹ L with I = I_t 1 + (I_a − I_t) a aᵀ for the axisymmetric body of axis a and inverse
// inertias ia (about the axis) and it (across it); a sphere: ω = L / I. On components, with a
// select for the sphere, so that vectorised loops (VelocityVerlet.cpp) inline it.
[[gnu::always_inline]] inline void omegaOf(double ia, double it, double Lx, double Ly, double Lz, double ax, double ay, double az,
                                           double& wx, double& wy, double& wz) {
  const double aL = ax * Lx + ay * Ly + az * Lz, k = (ia - it) * aL;
  const bool sphere = ia == it;
  wx = sphere ? it * Lx : it * Lx + k * ax;
  wy = sphere ? it * Ly : it * Ly + k * ay;
  wz = sphere ? it * Lz : it * Lz + k * az;
}

struct Particles {
  // Each column its own allocation, at its own page offset (StaggeredColumns.hpp).
  ParticleColumn<double> x, y, z;          // centre, m
  ParticleColumn<double> qw, qx, qy, qz;   // orientation (body +z is the axis)
  ParticleColumn<double> ax, ay, az;       // axis in the lab frame (from q)
  ParticleColumn<double> vx, vy, vz;       // m/s
  ParticleColumn<double> Lx, Ly, Lz;       // angular momentum about the centre, kg m²/s
  ParticleColumn<double> wx, wy, wz;       // angular velocity, rad/s (from L and the inertia)
  ParticleColumn<double> fx, fy, fz;       // force, N
  ParticleColumn<double> tx, ty, tz;       // torque about the centre, N m
  ParticleColumn<double> radius, length, half;  // R, L, h = (L − 2R)/2, m
  ParticleColumn<double> mass;
  ParticleColumn<double> inv_axial, inv_transverse;  // 1/I about the axis and across it, for ω = I⁻¹ L every step
  ParticleColumn<long long> id;
  ParticleColumn<std::int32_t> material;
  ParticleColumn<long long> parent_id;     // 0: an original particle
  ParticleColumn<std::int32_t> generation;
  // Which particles each thread takes in the particle loops (set by the pair kernel at each
  // neighbour build; not saved: results do not depend on it).
  ThreadRanges ranges;

  std::size_t size() const { return x.size(); }
  std::size_t bytes() const {
    return capacityBytes(x, y, z, qw, qx, qy, qz, ax, ay, az, vx, vy, vz, Lx, Ly, Lz, wx, wy, wz, fx, fy, fz, tx, ty, tz, radius,
                         length, half, mass, inv_axial, inv_transverse, id, material, parent_id, generation);
  }
  // Appends a particle at rest; returns its index.
  std::size_t add(long long id, int material, double radius, double length, double density, const Vec3& centre,
                  const Quat& orientation);
  void removeLast();
  // Renumbers the particles: particle i becomes the one that was order[i] (a permutation of
  // 0 … n − 1; SpatialOrder). Every column moves; `ranges` is left to the next balance.
  void permute(const std::vector<std::uint32_t>& order);

  Vec3 position(std::size_t i) const { return {x[i], y[i], z[i]}; }
  Vec3 velocity(std::size_t i) const { return {vx[i], vy[i], vz[i]}; }
  Vec3 omega(std::size_t i) const { return {wx[i], wy[i], wz[i]}; }
  Vec3 axis(std::size_t i) const { return {ax[i], ay[i], az[i]}; }
  Quat orientation(std::size_t i) const { return {qw[i], qx[i], qy[i], qz[i]}; }
  void setOrientation(std::size_t i, const Quat& q);
  void setVelocity(std::size_t i, const Vec3& v) { vx[i] = v.x; vy[i] = v.y; vz[i] = v.z; }
  // Sets ω and the matching angular momentum L = I ω.
  void setOmega(std::size_t i, const Vec3& w);
  // Turns particle i by dt ω (rotateBy) and takes ω = I⁻¹ L in the turned frame: a rod's turn
  // one particle at a time (firstHalfStep turns most rods in its vectorised loop). Out of line, in
  // a file built without the host's vector width, where GCC 12 would fuse the quaternion product
  // into vfmaddsub despite -ffp-contract=off (dem/CMakeLists.txt).
  void turn(std::size_t i, double dt);
  // ω = I⁻¹ L for particle i (omegaOf).
  void updateOmega(std::size_t i) {
    omegaOf(inv_axial[i], inv_transverse[i], Lx[i], Ly[i], Lz[i], ax[i], ay[i], az[i], wx[i], wy[i], wz[i]);
  }
  double kineticEnergy(std::size_t i) const;
  double aspectRatio(std::size_t i) const { return length[i] / (2 * radius[i]); }
  bool allSpheres() const;
  void save(ArchiveWriter& a) const;
  void load(ArchiveReader& a);

 private:
  // Every per-particle column of doubles (const or not, as the particles are).
  template <class Self>
  static auto doubleColumnsOf(Self& s) {
    return std::array{&s.x,  &s.y,  &s.z,  &s.qw, &s.qx, &s.qy, &s.qz, &s.ax, &s.ay, &s.az, &s.vx,
                      &s.vy, &s.vz, &s.Lx, &s.Ly, &s.Lz, &s.wx, &s.wy, &s.wz, &s.fx, &s.fy, &s.fz,
                      &s.tx, &s.ty, &s.tz, &s.radius, &s.length, &s.half, &s.mass, &s.inv_axial, &s.inv_transverse};
  }
};

}  // namespace needle::dem
