// Analytic walls: a plane (fixed, translating, or a servo-controlled lid) and the inside of a
// cylinder. For a spherocylinder the deepest point against either is at an end of its core
// segment, so each end is a contact of its own: exact, with up to two contacts per particle.
#pragma once
#include "dem/walls/Wall.hpp"

namespace needle::dem {

class PlaneWall final : public Wall {
 public:
  // normal: unit, pointing into the region the particles occupy.
  PlaneWall(std::string name, int material, const Vec3& point, const Vec3& normal);
  std::size_t apply(Particles& p, const MaterialTable& mt, ContactFlags flags, double dt,
                    std::vector<WallContact>* record) override;
  void advance(double dt) override;
  void resize(std::size_t particles) override {
    xi_.resize(6 * particles, 0.0);
    touching_.resize(particles, 0);
  }
  void copyHistory(std::size_t from, std::size_t to, int end_from, int end_to) override;
  void clearHistory(std::size_t particle) override;
  void save(std::vector<double>& out) const override;
  void load(const double*& in) override;
  void setVelocity(const Vec3& v) override {
    velocity_ = v;
    servo_ = false;
  }
  // Servo: the wall moves along its normal at u = v_max·clamp((F* − F)/F*, −1, 1), F the normal
  // reaction of the last step: into the bed while it presses less than F*, back when more.
  void setServo(double target_force, double max_speed) override;
  double position() const override { return dot(point_, normal_); }
  const Vec3& point() const { return point_; }
  const Vec3& normal() const { return normal_; }
  Vec3 velocity() const { return velocity_; }

 private:
  template <bool F, bool D>
  std::size_t applyT(Particles& p, const MaterialTable& mt, double dt, std::vector<WallContact>* record);
  Vec3 point_, normal_, velocity_;
  bool servo_ = false;
  double target_ = 0, max_speed_ = 0;
  std::vector<double> xi_;             // particles × 2 ends × 3
  std::vector<std::uint8_t> touching_;  // particles: had a contact last step (history to clear)
};

class CylinderWall final : public Wall {
 public:
  CylinderWall(std::string name, int material, const Vec3& axis_point, const Vec3& axis, double radius);
  std::size_t apply(Particles& p, const MaterialTable& mt, ContactFlags flags, double dt,
                    std::vector<WallContact>* record) override;
  void advance(double) override {}
  void resize(std::size_t particles) override {
    xi_.resize(6 * particles, 0.0);
    touching_.resize(particles, 0);
  }
  void copyHistory(std::size_t from, std::size_t to, int end_from, int end_to) override;
  void clearHistory(std::size_t particle) override;
  void save(std::vector<double>& out) const override;
  void load(const double*& in) override;

 private:
  template <bool F, bool D>
  std::size_t applyT(Particles& p, const MaterialTable& mt, double dt, std::vector<WallContact>* record);
  Vec3 point_, axis_;
  double radius_;
  std::vector<double> xi_;
  std::vector<std::uint8_t> touching_;
};

// Sums per-block partial results in a fixed order, so wall reactions do not depend on the
// number of threads (blocks of 1024 particles, independent of the thread count).
inline constexpr std::size_t kReductionBlock = 1024;

}  // namespace needle::dem
