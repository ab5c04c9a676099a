// Boundaries: the interface every wall effect implements (plane, cylinder interior, triangle
// mesh), their prescribed motions, and the reaction force and torque each one measures.
// One virtual call per wall per step; the loop over particles inside is plain.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "dem/contact/Materials.hpp"
#include "dem/math/Vec3.hpp"
#include "dem/particles/Particles.hpp"

namespace needle::dem {

struct ContactFlags {
  bool friction = true, damping = true;
};

// A contact a wall reports for breakage (internal loads): where on which particle, how hard.
struct WallContact {
  std::uint32_t particle;
  Vec3 point, force;  // lab frame; force on the particle
};

class Wall {
 public:
  virtual ~Wall() = default;
  const std::string& name() const { return name_; }
  int material() const { return material_; }

  // Adds the wall's contact forces and torques to the particles and records the reaction on
  // the wall (force(), torque() about reference()). Returns the number of contacts.
  virtual std::size_t apply(Particles& p, const MaterialTable& mt, ContactFlags flags, double dt,
                            std::vector<WallContact>* record) = 0;
  // Advances the prescribed motion over one step (after the forces of the step are known).
  virtual void advance(double dt) = 0;
  // Keeps per-particle tangential histories in step with the particle arrays.
  virtual void resize(std::size_t particles) = 0;
  // Moves particle `from`'s histories to `to` (after breakage or removal); `end` picks one end.
  virtual void copyHistory(std::size_t from, std::size_t to, int end_from, int end_to) = 0;
  virtual void clearHistory(std::size_t particle) = 0;
  // Serialises the motion state and histories (checkpoints).
  virtual void save(std::vector<double>& out) const = 0;
  virtual void load(const double*& in) = 0;

  Vec3 force() const { return force_; }     // on the wall, N
  Vec3 torque() const { return torque_; }   // on the wall about reference(), N m
  Vec3 reference() const { return reference_; }
  double work() const { return work_; }     // cumulative work done by the wall on the particles, J

  // Motion control used by phases: rotation rate about the wall's axis (rad/s), translation
  // velocity (m/s), or a servo that presses with a set force (N).
  virtual void setRotation(double /*omega*/) {}
  virtual void setVelocity(const Vec3& /*v*/) {}
  virtual void setServo(double /*target_force*/, double /*max_speed*/) {}
  virtual double rotationRate() const { return 0; }
  virtual double position() const { return 0; }  // along the normal or axis, for the series (m)

 protected:
  Wall(std::string name, int material) : name_(std::move(name)), material_(material) {}
  std::string name_;
  int material_;
  Vec3 force_, torque_, reference_;
  double work_ = 0;
};

}  // namespace needle::dem
