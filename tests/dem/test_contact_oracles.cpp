// The contact law against its oracles: head-on restitution (sphere–sphere, sphere–wall, rod
// tip–tip), the Hertz contact time, and the static Hertz overlap of a resting sphere.
#include <catch2/catch.hpp>

#include "dem/DemTestSupport.hpp"

using namespace needle::dem;
using namespace needle::dem::test;

namespace {

// Runs until the pair (or the particle and the wall) has separated; returns the ratio of the
// normal relative speeds after and before, and the time the bodies overlapped.
struct Bounce {
  double restitution, contact_time;
};

Bounce twoBody(Simulation& sim, const Vec3& axis_of_motion, double v0, bool wall) {
  Particles& p = sim.particles();
  double t_contact = 0;
  bool touched = false;
  for (long s = 0; s < 2000000; ++s) {
    sim.advance();
    const bool touching = (wall ? sim.wallContacts() : sim.pairContacts()) > 0;
    if (touching) {
      t_contact += sim.dt();
      touched = true;
    } else if (touched) {
      break;
    }
  }
  REQUIRE(touched);
  const double v_after = wall ? dot(p.velocity(0), axis_of_motion) : dot(p.velocity(1) - p.velocity(0), axis_of_motion);
  return {v_after / v0, t_contact};
}

}  // namespace

TEST_CASE("head-on restitution equals the input coefficient", "[dem][contact][oracle]") {
  for (double e : {0.6, 0.9}) {
    Props m;
    m.restitution = e;
    const double R = 1e-3, v = 0.1;
    SECTION("sphere-sphere, e = " + std::to_string(e)) {
      Simulation sim(makeScene(sceneJson(m, R, 1.0, 2, {"friction", "contact_damping"}, nlohmann::json::array(), 0.02)), namedEffects());
      place(sim.particles(), 0, {-R - 1e-6, 0, 0}, {0, 0, 1}, {v, 0, 0});
      place(sim.particles(), 1, {R + 1e-6, 0, 0}, {0, 0, 1}, {-v, 0, 0});
      restart(sim);
      const Bounce b = twoBody(sim, {1, 0, 0}, 2 * v, false);
      CHECK(b.restitution == Approx(e).epsilon(0.005));
    }
    SECTION("sphere-wall, e = " + std::to_string(e)) {
      Simulation sim(makeScene(sceneJson(m, R, 1.0, 1, {"friction", "contact_damping"},
                                         {plane("floor", {0, 0, 0}, {0, 0, 1})}, 0.02)), namedEffects());
      place(sim.particles(), 0, {0, 0, R + 1e-6}, {0, 0, 1}, {0, 0, -v});
      restart(sim);
      const Bounce b = twoBody(sim, {0, 0, 1}, v, true);
      CHECK(b.restitution == Approx(e).epsilon(0.005));
    }
    SECTION("rod tip-tip, e = " + std::to_string(e)) {
      const double L = 20 * R;
      Simulation sim(makeScene(sceneJson(m, R, 10.0, 2, {"friction", "contact_damping"}, nlohmann::json::array(), 0.02)), namedEffects());
      place(sim.particles(), 0, {-L / 2 - 1e-6, 0, 0}, {1, 0, 0}, {v, 0, 0});
      place(sim.particles(), 1, {L / 2 + 1e-6, 0, 0}, {1, 0, 0}, {-v, 0, 0});
      restart(sim);
      const Bounce b = twoBody(sim, {1, 0, 0}, 2 * v, false);
      CHECK(b.restitution == Approx(e).epsilon(0.005));
    }
  }
}

TEST_CASE("Hertz contact time: 2.87 (m*^2 / (R* E*^2 v))^(1/5)", "[dem][contact][oracle]") {
  Props m;
  const double R = 1e-3, v = 0.1;
  Simulation sim(makeScene(sceneJson(m, R, 1.0, 2, {"friction"}, nlohmann::json::array(), 0.01)), namedEffects());  // elastic: no damping
  place(sim.particles(), 0, {-R - 1e-7, 0, 0}, {0, 0, 1}, {v / 2, 0, 0});
  place(sim.particles(), 1, {R + 1e-7, 0, 0}, {0, 0, 1}, {-v / 2, 0, 0});
  restart(sim);
  const Bounce b = twoBody(sim, {1, 0, 0}, v, false);
  const double mstar = sim.particles().mass[0] / 2, Rstar = R / 2;
  const double Estar = m.young / (2 * (1 - m.poisson * m.poisson));
  const double tc = 2.87 * std::pow(mstar * mstar / (Rstar * Estar * Estar * v), 0.2);
  INFO("contact time " << b.contact_time << " s, Hertz " << tc << " s, dt " << sim.dt());
  CHECK(b.contact_time == Approx(tc).epsilon(0.02));
  CHECK(b.restitution == Approx(1.0).epsilon(1e-3));  // elastic
}

TEST_CASE("a resting sphere sinks to the static Hertz overlap", "[dem][contact][oracle]") {
  Props m;
  const double R = 1e-3;
  Simulation sim(makeScene(sceneJson(m, R, 1.0, 1, {"gravity", "friction", "contact_damping"},
                                     {plane("floor", {0, 0, 0}, {0, 0, 1})}, 0.05)), namedEffects());
  place(sim.particles(), 0, {0, 0, R}, {0, 0, 1});
  restart(sim);
  for (int s = 0; s < 200000; ++s) sim.advance();
  const Particles& p = sim.particles();
  const double Estar = m.young / (2 * (1 - m.poisson * m.poisson));
  const double delta = std::pow(3 * p.mass[0] * 9.81 / (4 * Estar * std::sqrt(R)), 2.0 / 3.0);
  INFO("overlap " << R - p.z[0] << " m, Hertz " << delta << " m");
  CHECK(R - p.z[0] == Approx(delta).epsilon(1e-4));
  CHECK(std::abs(p.vz[0]) < 1e-9);
}
