// See BodyForces.hpp.
#include "dem/sim/BodyForces.hpp"

namespace needle::dem {

namespace {

class Gravity final : public BodyForce {
 public:
  explicit Gravity(const Vec3& g) : g_(g) {}
  const char* name() const override { return "gravity"; }
  void apply(Particles& p, std::size_t first, std::size_t last) const override {
    for (std::size_t i = first; i < last; ++i) {
      p.fx[i] += p.mass[i] * g_.x;
      p.fy[i] += p.mass[i] * g_.y;
      p.fz[i] += p.mass[i] * g_.z;
    }
  }

 private:
  Vec3 g_;
};

// F = −c m v and τ = −c L: relaxes a falling bed; not a physical force of the paper.
class ViscousDamping final : public BodyForce {
 public:
  explicit ViscousDamping(double c) : c_(c) {}
  const char* name() const override { return "viscous_damping"; }
  void apply(Particles& p, std::size_t first, std::size_t last) const override {
    for (std::size_t i = first; i < last; ++i) {
      p.fx[i] -= c_ * p.mass[i] * p.vx[i];
      p.fy[i] -= c_ * p.mass[i] * p.vy[i];
      p.fz[i] -= c_ * p.mass[i] * p.vz[i];
      p.tx[i] -= c_ * p.Lx[i];
      p.ty[i] -= c_ * p.Ly[i];
      p.tz[i] -= c_ * p.Lz[i];
    }
  }

 private:
  double c_;
};

struct Row {
  const char* name;
  std::unique_ptr<BodyForce> (*make)(const Scene&);
};
constexpr Row kRows[] = {
    {"gravity", [](const Scene& s) -> std::unique_ptr<BodyForce> { return std::make_unique<Gravity>(s.gravity); }},
    {"viscous_damping", [](const Scene& s) -> std::unique_ptr<BodyForce> { return std::make_unique<ViscousDamping>(s.viscous_damping); }},
};

}  // namespace

std::vector<std::unique_ptr<BodyForce>> makeBodyForces(const Scene& scene) {
  std::vector<std::unique_ptr<BodyForce>> out;
  for (const Row& r : kRows)
    if (scene.has(r.name)) out.push_back(r.make(scene));
  return out;
}

}  // namespace needle::dem
