// Scenes for the DEM tests, built in memory: one material, optional walls, particles placed
// by hand (after construction) rather than inserted.
#pragma once
#include <nlohmann/json.hpp>

#include <cmath>
#include <stdexcept>

#include "dem/breakage/Breakage.hpp"
#include "dem/effects/EffectRegistry.hpp"
#include "dem/scene/Scene.hpp"
#include "dem/sim/Simulation.hpp"
#include "dem/sim/WorkClock.hpp"

namespace needle::dem::test {

struct Props {
  double density = 2500, young = 1e7, poisson = 0.3, friction = 0.5, restitution = 0.6;
};

// A scene with `count` particles inserted in a big box far from everything (moved by the test),
// the given effects and walls; time step `fraction` of the Rayleigh time.
inline nlohmann::json sceneJson(const Props& m, double radius, double aspect, long count, nlohmann::json effects,
                                nlohmann::json walls = nlohmann::json::array(), double fraction = 0.05) {
  nlohmann::json s = {
      {"seed", 7},
      {"materials", {{{"name", "p"}, {"density", m.density}, {"young", m.young}, {"poisson", m.poisson}}}},
      {"interactions", {{{"between", {"p", "p"}}, {"friction", m.friction}, {"restitution", m.restitution}}}},
      {"particles",
       {{{"material", "p"}, {"count", count}, {"radius", radius}, {"aspect_ratio", aspect},
         {"region", {{"box", {{"min", {10.0, 10.0, 10.0}}, {"max", {11.0, 11.0, 11.0}}}}}}}}},
      {"walls", walls},
      {"effects", effects},
      {"time_step", {{"fraction_of_rayleigh", fraction}}},
      {"phases", {{{"name", "run"}, {"steps", 1}}}}};
  return s;
}

inline nlohmann::json plane(const char* name, std::array<double, 3> point, std::array<double, 3> normal) {
  return {{"name", name}, {"type", "plane"}, {"material", "p"}, {"point", point}, {"normal", normal}};
}

inline Scene makeScene(const nlohmann::json& j) { return Scene::fromJson(j, "test-scene.json", "."); }

// The effects a scene names, built as needle-dem builds them; their work clock W stays 0 (no
// run drives it here).
inline const WorkClock kNoWork;
inline EffectMaker namedEffects() { return sceneEffects(kNoWork); }

// The simulation's breakage effect (the scene must name "breakage").
inline BreakageEffect& breakageOf(Simulation& sim) {
  for (auto& e : sim.effects())
    if (auto* b = dynamic_cast<BreakageEffect*>(e.get())) return *b;
  throw std::logic_error("the scene names no breakage effect");
}

inline void place(Particles& p, std::size_t i, const Vec3& c, const Vec3& axis, const Vec3& v = {}, const Vec3& w = {}) {
  p.x[i] = c.x;
  p.y[i] = c.y;
  p.z[i] = c.z;
  p.setOrientation(i, fromAxis((1.0 / norm(axis)) * axis));
  p.setVelocity(i, v);
  p.setOmega(i, w);
}

// After moving particles by hand: a fresh list and the forces at the new state.
inline void restart(Simulation& sim) {
  sim.particlesChanged();
  sim.computeForces();
}

inline Vec3 totalMomentum(const Particles& p) {
  Vec3 P;
  for (std::size_t i = 0; i < p.size(); ++i) P += p.mass[i] * p.velocity(i);
  return P;
}

inline Vec3 totalAngularMomentum(const Particles& p) {
  Vec3 L;
  for (std::size_t i = 0; i < p.size(); ++i) L += cross(p.position(i), p.mass[i] * p.velocity(i)) + Vec3{p.Lx[i], p.Ly[i], p.Lz[i]};
  return L;
}

// A box of mixed rods falling under gravity onto a floor, inside four walls.
inline nlohmann::json boxScene(long count, double aspect, long steps, double height = 0.08) {
  Props m;
  nlohmann::json j = sceneJson(m, 1e-3, aspect, count, {"gravity", "friction", "contact_damping"},
                               {plane("floor", {0, 0, 0}, {0, 0, 1}), plane("x0", {-0.03, 0, 0}, {1, 0, 0}),
                                plane("x1", {0.03, 0, 0}, {-1, 0, 0}), plane("y0", {0, -0.03, 0}, {0, 1, 0}),
                                plane("y1", {0, 0.03, 0}, {0, -1, 0})},
                               0.2);
  j["particles"][0]["region"] = {{"box", {{"min", {-0.03, -0.03, 0.0}}, {"max", {0.03, 0.03, height}}}}};
  j["phases"] = {{{"name", "fall"}, {"steps", steps}}};
  return j;
}

// Every particle's position, velocity, angular velocity and first quaternion components, for
// bit-for-bit comparisons of two runs.
inline std::vector<double> state(const Particles& p) {
  std::vector<double> s;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (double v : {p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i], p.wx[i], p.wy[i], p.wz[i], p.qw[i], p.qx[i]}) s.push_back(v);
  return s;
}

}  // namespace needle::dem::test
