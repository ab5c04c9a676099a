// Analytic walls: a plane (fixed, translating, or a servo-controlled lid) and the inside of a
// cylinder. For a spherocylinder the deepest point against either is at an end of its core
// segment, so each end is a contact of its own: exact, with up to two contacts per particle.
#pragma once
#include "dem/walls/EndHistories.hpp"
#include "dem/walls/NearParticles.hpp"
#include "dem/walls/Wall.hpp"

namespace needle::dem {

class PlaneWall final : public Wall {
 public:
  // normal: unit, pointing into the region the particles occupy.
  PlaneWall(std::string name, int material, const Vec3& point, const Vec3& normal);
  void block(std::size_t b) override;
  void advance(double dt) override;
  void resize(std::size_t particles) override {
    hist_.resize(particles);
    near_.invalidate();
  }
  void neighborsRebuilt(const Particles& p, double reach, double travel) override;
  void splitHistory(const Particles& p, std::size_t parent, std::size_t daughter) override;
  void clearHistory(std::size_t particle) override { hist_.clear(particle); }
  void permute(const std::vector<std::uint32_t>& order) override {
    hist_.permute(order);
    near_.invalidate();
  }
  bool blocks(const Vec3& centre, const Vec3& axis, double half, double radius) const override;
  std::size_t bytes() const override { return hist_.bytes() + near_.bytes(); }
  void save(std::vector<double>& out) const override;
  void load(const double*& in) override;
  void setVelocity(const Vec3& v) override { motion_ = {v, {}, false, 0, 0}; }
  // Servo along the normal unless a direction is given (LinearMotion).
  void setServo(double target_force, double max_speed, const Vec3& direction) override {
    motion_ = {{}, norm2(direction) > 0 ? direction : normal_, true, target_force, max_speed};
  }
  double servoTarget() const override { return motion_.servo ? motion_.target : 0; }
  double position() const override { return dot(point_, normal_); }
  const Vec3& point() const { return point_; }
  const Vec3& normal() const { return normal_; }
  Vec3 velocity() const { return motion_.velocity; }
  double overlap(const Particles& p, std::size_t i, int end) const;

 private:
  void prepare() override;
  template <bool F, bool D>
  void blockT(std::size_t b);
  double gap(const Particles& p, std::size_t i) const;  // of the capsule, negative if it overlaps
  Vec3 point_, normal_;
  std::vector<double> props_;  // the law's Y*, G*, μ, β per particle material against the wall's
  LinearMotion motion_;
  EndHistories hist_;
  NearParticles near_;
};

// The inside of a cylinder (a drum: the deepest point is at a core end, up to two contacts), or
// its outside (a shaft, a roller: one contact where the core comes closest to the axis); it can
// translate or hold a force like a plane.
class CylinderWall final : public Wall {
 public:
  CylinderWall(std::string name, int material, const Vec3& axis_point, const Vec3& axis, double radius, bool inside);
  void block(std::size_t b) override;
  void advance(double dt) override;
  void setVelocity(const Vec3& v) override { motion_ = {v, {}, false, 0, 0}; }
  void setServo(double target_force, double max_speed, const Vec3& direction) override {
    motion_ = {{}, (1.0 / norm(direction)) * direction, true, target_force, max_speed};
  }
  double servoTarget() const override { return motion_.servo ? motion_.target : 0; }
  void resize(std::size_t particles) override {
    hist_.resize(particles);
    near_.invalidate();
  }
  void neighborsRebuilt(const Particles& p, double reach, double travel) override;
  void splitHistory(const Particles& p, std::size_t parent, std::size_t daughter) override;
  void clearHistory(std::size_t particle) override { hist_.clear(particle); }
  void permute(const std::vector<std::uint32_t>& order) override {
    hist_.permute(order);
    near_.invalidate();
  }
  bool blocks(const Vec3& centre, const Vec3& axis, double half, double radius) const override;
  std::size_t bytes() const override { return hist_.bytes() + near_.bytes(); }
  void save(std::vector<double>& out) const override;
  void load(const double*& in) override;

 private:
  template <bool F, bool D>
  void blockT(std::size_t b);
  Vec3 point_, axis_;
  double radius_;
  bool inside_;
  LinearMotion motion_;
  EndHistories hist_;
  NearParticles near_;
  double gapBound(const Particles& p, std::size_t i) const;
  double overlap(const Particles& p, std::size_t i, int end) const;
};


}  // namespace needle::dem
