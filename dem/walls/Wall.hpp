// Boundaries: the interface every wall effect implements (plane, cylinder interior, triangle
// mesh), their prescribed motions, and the reaction force and torque each one measures.
// A few virtual calls per wall and block of particles per step; the loop over particles inside is
// plain.
#pragma once
#include <algorithm>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "dem/contact/Materials.hpp"
#include "dem/math/Vec3.hpp"
#include "dem/particles/Particles.hpp"
#include "dem/walls/BlockReduction.hpp"

namespace needle::dem {

struct ContactFlags {
  bool friction = true, damping = true;
};

// A translation that is either prescribed or a servo holding a set force:
//   u = v_max · clamp((F* − F)/F*, −1, 1) along the pressing direction, with F the force the
// particles pressed back with in the last step: into the bed while it presses less than F*.
struct LinearMotion {
  Vec3 velocity, direction;
  bool servo = false;
  double target = 0, max_speed = 0;
  void update(const Vec3& force_on_wall) {
    if (!servo) return;
    const double pressing = -dot(force_on_wall, direction);
    velocity = max_speed * std::clamp((target - pressing) / target, -1.0, 1.0) * direction;
  }
  void save(std::vector<double>& out) const {
    for (double v : {velocity.x, velocity.y, velocity.z, direction.x, direction.y, direction.z, servo ? 1.0 : 0.0, target, max_speed})
      out.push_back(v);
  }
  void load(const double*& in) {
    velocity = {in[0], in[1], in[2]};
    direction = {in[3], in[4], in[5]};
    servo = in[6] != 0;
    target = in[7];
    max_speed = in[8];
    in += 9;
  }
};

inline constexpr double kTouching = 1e-9;  // relative overlap that counts as touching, not blocking

class Wall {
 public:
  virtual ~Wall() = default;
  const std::string& name() const { return name_; }
  int material() const { return material_; }

  // Adds the wall's contact forces and torques to the particles and records the reaction on
  // the wall (force(), torque() about reference()), in blocks of kReductionBlock particles, so
  // that every wall's blocks can share one parallel region (applyWalls, WallPass.hpp):
  // begin() on one thread; block(b) once for each block, on any thread; end() on one thread,
  // which returns the number of contacts and appends the recorded ones.
  void begin(Particles& p, const MaterialTable& mt, ContactFlags flags, double dt, bool record) {
    pass_ = {&p, &mt, flags, dt};
    sums_.begin(blockCount(p.size()), record);
    prepare();
  }
  virtual void block(std::size_t b) = 0;
  std::size_t end(std::vector<WallContact>* record) { return sums_.finish(record, force_, torque_); }
  static std::size_t blockCount(std::size_t particles) { return (particles + kReductionBlock - 1) / kReductionBlock; }
  // Whether a block's contacts cost enough to be worth a second thread from kParallelMinParticles
  // particles on (a mesh's triangle search), not only from kParallelMinParticlesLight.
  virtual bool costly() const { return false; }
  // Advances the prescribed motion over one step (after the forces of the step are known).
  virtual void advance(double dt) = 0;
  // Keeps per-particle tangential histories in step with the particle arrays.
  virtual void resize(std::size_t particles) = 0;
  // After particle `parent` split (p holds both daughters already): the daughter left at
  // `parent` keeps the history of the −axis end, the new particle `daughter` takes the +axis
  // end; a daughter's new end that already touches the wall starts force-free (its overlap
  // becomes an offset, as for pair contacts), contacts elsewhere start afresh. The per-particle
  // state grows to p.size(), and a near list stays valid (the daughter is near where the
  // parent was: NearParticles::addDaughter).
  virtual void splitHistory(const Particles& p, std::size_t parent, std::size_t daughter) = 0;
  virtual void clearHistory(std::size_t particle) = 0;
  // The particles were renumbered (Particles::permute): particle i is the one that was
  // order[i]. The histories follow their particles; a near list is dropped (the neighbour build
  // that follows makes it again).
  virtual void permute(const std::vector<std::uint32_t>& order) = 0;
  // The neighbour list was just built: a wall may note which particles can reach it before the
  // next build (NearParticles), those within `reach` of it, while no particle's surface moves
  // more than `travel` before then (half the list's skin).
  virtual void neighborsRebuilt(const Particles& /*p*/, double /*reach*/, double /*travel*/) {}
  // Whether a capsule (core centre, unit axis, core half-length, radius) placed now would
  // overlap the wall (by more than kTouching of its radius: resting on it is allowed) or lie
  // behind it: insertion places particles only where no wall blocks them.
  virtual bool blocks(const Vec3& centre, const Vec3& axis, double half, double radius) const = 0;
  // Bytes held: per-particle histories, and a mesh's triangles and bins.
  virtual std::size_t bytes() const = 0;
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
  // direction: the way the wall moves to press harder (a plane's normal when zero).
  virtual void setServo(double /*target_force*/, double /*max_speed*/, const Vec3& /*direction*/) {}
  virtual double servoTarget() const { return 0; }  // the force a servo holds (N); 0 without one
  virtual double rotationRate() const { return 0; }
  virtual double position() const { return 0; }  // along the normal or axis, for the series (m)

 protected:
  Wall(std::string name, int material) : name_(std::move(name)), material_(material) {}
  // What begin() was given, for block(); and begin()'s own part for a wall (tables that all
  // blocks read).
  struct Pass {
    Particles* p = nullptr;
    const MaterialTable* mt = nullptr;
    ContactFlags flags;
    double dt = 0;
  };
  virtual void prepare() {}
  // Calls body(F, D) with the contact flags as compile-time constants (std::bool_constant), for
  // the walls' loops templated on friction and damping.
  template <class Body>
  static void withFlags(ContactFlags f, Body&& body) {
    if (f.friction) {
      if (f.damping) body(std::true_type{}, std::true_type{});
      else body(std::true_type{}, std::false_type{});
    } else {
      if (f.damping) body(std::false_type{}, std::true_type{});
      else body(std::false_type{}, std::false_type{});
    }
  }
  Pass pass_;
  BlockSums sums_;
  std::string name_;
  int material_;
  Vec3 force_, torque_, reference_;
  double work_ = 0;
};

}  // namespace needle::dem
