// Materials and the contact properties of every material pair: the equivalent moduli of the
// paper (E_eq = [(1−ν1²)/E1 + (1−ν2²)/E2]⁻¹, G_eq = [2(2−ν1)(1+ν1)/E1 + 2(2−ν2)(1+ν2)/E2]⁻¹,
// i.e. LIGGGHTS' Y* and G*), the friction coefficient and the restitution coefficient.
#pragma once
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

namespace needle::dem {

struct Material {
  std::string name;
  double density = 0;   // kg/m³ (particles)
  double young = 0;     // Pa
  double poisson = 0;
  double tensile_strength = 0, shear_strength = 0;  // Pa; 0: unbreakable (breakage, issue 4)
  double shearModulus() const { return young / (2 * (1 + poisson)); }
};

struct PairProperties {
  double Ystar = 0, Gstar = 0, mu = 0, restitution = 1;
  double beta = 0;  // ln e / sqrt(ln² e + π²) (<= 0); the damping factor of LIGGGHTS' hertz model
};

inline PairProperties pairProperties(const Material& a, const Material& b, double mu, double e) {
  PairProperties p;
  p.Ystar = 1.0 / ((1 - a.poisson * a.poisson) / a.young + (1 - b.poisson * b.poisson) / b.young);
  p.Gstar = 1.0 / (2 * (2 - a.poisson) * (1 + a.poisson) / a.young + 2 * (2 - b.poisson) * (1 + b.poisson) / b.young);
  p.mu = mu;
  p.restitution = e;
  const double le = std::log(e);
  p.beta = e >= 1 ? 0.0 : le / std::sqrt(le * le + std::numbers::pi * std::numbers::pi);
  return p;
}

// Pair properties for every ordered pair of materials, row-major.
struct MaterialTable {
  std::vector<Material> materials;
  std::vector<PairProperties> pairs;
  std::size_t size() const { return materials.size(); }
  const PairProperties& pair(int a, int b) const { return pairs[static_cast<std::size_t>(a) * size() + b]; }
};

}  // namespace needle::dem
