// A rigid triangle mesh (an impeller blade, a lid, any solid) with a prescribed motion:
// rotation about an axis and/or translation. Particles are taken into the mesh's own frame,
// where the triangles sit still in fixed bins. Each sphere-end of a particle is tested against
// the faces (like a plane) and the middle of its core against the edges; contacts closer than
// one particle radius on the particle are one contact (the deepest), so a particle touching
// two coplanar triangles at their shared edge is pushed once.
#pragma once
#include <array>
#include <filesystem>

#include "dem/walls/NearParticles.hpp"
#include "dem/walls/Stl.hpp"
#include "dem/math/Capacity.hpp"
#include "dem/walls/Wall.hpp"

namespace needle::dem {

class MeshWall final : public Wall {
 public:
  // axis_point/axis: the rotation axis (used once setRotation is called).
  MeshWall(std::string name, int material, std::vector<Triangle> triangles, const Vec3& axis_point, const Vec3& axis);
  void block(std::size_t b) override;
  bool costly() const override { return true; }
  void advance(double dt) override;
  void resize(std::size_t particles) override;
  void neighborsRebuilt(const Particles& p, double reach, double travel) override;
  void splitHistory(const Particles& p, std::size_t parent, std::size_t daughter) override;
  void clearHistory(std::size_t particle) override;
  void permute(const std::vector<std::uint32_t>& order) override;
  // Blocked within R of a face, or inside a closed mesh (a blade) by the parity of a ray.
  bool blocks(const Vec3& centre, const Vec3& axis, double half, double radius) const override;
  std::size_t bytes() const override { return capacityBytes(tris_, cell_start_, cell_tris_, history_) + near_.bytes(); }
  void save(std::vector<double>& out) const override;
  void load(const double*& in) override;
  void setRotation(double omega) override { omega_ = omega; }
  void setVelocity(const Vec3& v) override { velocity_ = v; }
  double rotationRate() const override { return omega_; }
  double angle() const { return angle_; }
  std::size_t triangles() const { return tris_.size(); }

  static constexpr int kMaxContacts = 4;
  struct History {
    std::int32_t triangle = -1, slot = -1;
    Vec3 xi;
  };

 private:
  void prepare() override;
  template <bool F, bool D>
  void blockT(std::size_t b);
  void buildBins(double reach);
  double gapBound(const Particles& p, std::size_t i, double within) const;
  template <class Visit>
  void forEachTriangleNear(const Vec3& e0, const Vec3& e1, double pad, Visit&& visit) const;
  Vec3 toBody(const Vec3& lab) const;      // a point
  Vec3 toLab(const Vec3& body) const;
  Vec3 dirToBody(const Vec3& lab) const;   // a direction
  Vec3 dirToLab(const Vec3& body) const;

  std::vector<Triangle> tris_;
  bool closed_ = false;  // every edge shared by two faces
  Vec3 axis_point_, axis_;
  double omega_ = 0, angle_ = 0;
  Vec3 velocity_, offset_;
  // Bins over the triangles in the body frame.
  Vec3 lo_;
  double cell_ = 0, reach_ = 0;
  long nb_[3] = {0, 0, 0};
  std::vector<std::uint32_t> cell_start_, cell_tris_;
  std::vector<History> history_;  // particles × kMaxContacts
  double radius_ = 0;             // of the farthest vertex from the axis
  NearParticles near_;
};

}  // namespace needle::dem
