// One sphere-end of a particle against a wall surface point: the contact law with R* = R and
// m* = m (LIGGGHTS' walls), the contact radius R − δ/2, and the bookkeeping every wall shares.
#pragma once
#include "dem/contact/HertzMindlin.hpp"
#include "dem/particles/Particles.hpp"
#include "dem/walls/Wall.hpp"

namespace needle::dem {

// end: a point on the particle's axis; n: unit normal from the wall into the particle;
// delta: overlap; wall_velocity: velocity of the wall at the contact. Adds force and torque
// to particle i and returns the force on it.
template <bool kFriction, bool kDamping>
inline Vec3 wallContact(Particles& p, std::size_t i, const Vec3& end, const Vec3& n, double delta,
                        const Vec3& wall_velocity, const PairProperties& pp, Vec3& xi, double dt, Vec3& point) {
  point = end - (p.radius[i] - 0.5 * delta) * n;
  const Vec3 r = point - p.position(i);
  const Vec3 v = p.velocity(i) + cross(p.omega(i), r) - wall_velocity;
  const ContactResult c = hertzMindlin<kFriction, kDamping>(pp, n, delta, v, p.radius[i], p.mass[i], xi, dt);
  const Vec3 t = cross(r, c.force);
  p.fx[i] += c.force.x;
  p.fy[i] += c.force.y;
  p.fz[i] += c.force.z;
  p.tx[i] += t.x;
  p.ty[i] += t.y;
  p.tz[i] += t.z;
  return c.force;
}

}  // namespace needle::dem
