// The effect registry and the hooks of dem/sim/Effect.hpp: the registry knows only names the
// scene reader accepts, and docs/design.md's worked example (a drag applied after the forces)
// plugs into the step and follows its analytic decay.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "dem/DemTestSupport.hpp"

using namespace needle::dem;
using namespace needle::dem::test;

namespace {

// docs/design.md, "Adding an effect that works inside the step": keep the two in step.
class AfterForcesDrag final : public Effect {
 public:
  explicit AfterForcesDrag(double c) : c_(c) {}
  const char* name() const override { return "after_forces_drag"; }
  bool acting() const override { return true; }
  void afterForces(Simulation& sim) override {
    Particles& p = sim.particles();
    for (std::size_t i = 0; i < p.size(); ++i) {
      p.fx[i] -= c_ * p.mass[i] * p.vx[i];
      p.fy[i] -= c_ * p.mass[i] * p.vy[i];
      p.fz[i] -= c_ * p.mass[i] * p.vz[i];
    }
  }

 private:
  double c_;
};

constexpr double kDrag = 40.0;  // 1/s
constexpr double kV0 = 0.3;     // m/s

// One free sphere moving at kV0 along x, nothing else named (with `body_drag`: the
// viscous_damping body force of rate kDrag).
nlohmann::json freeSphere(bool body_drag) {
  nlohmann::json j = sceneJson(Props{}, 1e-3, 1.0, 1, body_drag ? nlohmann::json{"viscous_damping"} : nlohmann::json::array());
  if (body_drag) j["viscous_damping"] = kDrag;
  return j;
}

void launch(Simulation& sim) {
  sim.particles().vx[0] = kV0;
  sim.computeForces();
}

}  // namespace

TEST_CASE("every registered effect is a name the scene reader accepts", "[dem][effects]") {
  const std::vector<std::string> known = knownEffects();
  for (const std::string& e : registeredEffects()) {
    INFO(e);
    CHECK(std::find(known.begin(), known.end(), e) != known.end());
  }
  CHECK(registeredEffects() == std::vector<std::string>{"breakage"});
}

TEST_CASE("an effect plugged in by its own maker acts after the forces", "[dem][effects]") {
  const EffectMaker drag = [](const Scene&, Simulation&) {
    std::vector<std::unique_ptr<Effect>> e;
    e.push_back(std::make_unique<AfterForcesDrag>(kDrag));
    return e;
  };
  Simulation by_effect(makeScene(freeSphere(false)), drag);
  Simulation by_body_force(makeScene(freeSphere(true)), namedEffects());
  CHECK(by_effect.builtEffects() == std::vector<std::string>{"after_forces_drag"});
  CHECK(by_body_force.effects().empty());
  launch(by_effect);
  launch(by_body_force);
  // The first forces of a run (computeForces) call no effect: the step's hook does it here.
  by_effect.effects()[0]->afterForces(by_effect);
  const long steps = static_cast<long>(std::ceil(0.05 / by_effect.dt()));  // two decay times
  bool same = true;
  for (long s = 0; s < steps; ++s) {
    by_effect.advance();
    by_body_force.advance();
    same = same && by_effect.particles().vx[0] == by_body_force.particles().vx[0] &&
           by_effect.particles().x[0] == by_body_force.particles().x[0];
  }
  // The body force adds −c m v where the forces are cleared, the effect after them: with no
  // other force on the sphere both see the same velocity, so the same bits.
  CHECK(same);
  // v(t) = v0 exp(−c t). The drag is taken at the half-step velocity, so the velocity falls by
  // (1 − c dt) a step against e^(−c dt): a relative error of about (c t)(c dt)/2 by time t.
  const double t = by_effect.time();
  const double cdt = kDrag * by_effect.dt();
  CHECK(by_effect.particles().vx[0] == Approx(kV0 * std::exp(-kDrag * t)).epsilon(kDrag * t * cdt));
  CHECK(by_effect.particles().vx[0] < 0.2 * kV0);  // it did decay: about e^−2
  CHECK(by_effect.timings().effects > 0);
}
