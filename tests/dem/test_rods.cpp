// Spherocylinder dynamics against their oracles: friction on an incline (stick below
// tan θ = μ, slide with g(sin θ − μ cos θ) above), a rod dropped flat (two contacts, no spin),
// momentum and angular momentum of an isolated colliding pair, energy without damping, force
// and torque continuous as rods turn through parallel, and a mesh plane equal to a plane.
#include <catch2/catch.hpp>

#include <filesystem>
#include <numbers>

#include "dem/DemTestSupport.hpp"
#include "dem/walls/Stl.hpp"

using namespace needle::dem;
using namespace needle::dem::test;

namespace {
constexpr double kR = 1e-3;

// Gravity tilted by θ about y: an incline of angle θ in the frame of the floor.
Simulation rodOnIncline(double theta_deg, double mu) {
  Props m;
  m.friction = mu;
  nlohmann::json j = sceneJson(m, kR, 5.0, 1, {"gravity", "friction", "contact_damping"}, {plane("floor", {0, 0, 0}, {0, 0, 1})}, 0.05);
  const double th = theta_deg * std::numbers::pi / 180;
  j["gravity"] = {9.81 * std::sin(th), 0.0, -9.81 * std::cos(th)};
  Simulation sim(makeScene(j), namedEffects());
  place(sim.particles(), 0, {0, 0, kR}, {1, 0, 0});  // axis along the slope
  restart(sim);
  return sim;
}
}  // namespace

TEST_CASE("a rod on an incline sticks below tan(theta) = mu and slides above", "[dem][rods][oracle]") {
  const double mu = 0.5;
  SECTION("sticks at 20 degrees (tan = 0.36)") {
    Simulation sim = rodOnIncline(20, mu);
    for (int s = 0; s < 40000; ++s) sim.advance();
    const double x1 = sim.particles().x[0];
    for (int s = 0; s < 20000; ++s) sim.advance();
    CHECK(std::abs(sim.particles().x[0] - x1) < 1e-9);  // no creep once stuck
    CHECK(std::abs(sim.particles().vx[0]) < 1e-7);
  }
  SECTION("slides at 35 degrees (tan = 0.70) with a = g (sin - mu cos)") {
    Simulation sim = rodOnIncline(35, mu);
    for (int s = 0; s < 20000; ++s) sim.advance();  // past the landing transient
    const double v1 = sim.particles().vx[0], t1 = sim.time();
    for (int s = 0; s < 20000; ++s) sim.advance();
    const double a = (sim.particles().vx[0] - v1) / (sim.time() - t1);
    const double th = 35 * std::numbers::pi / 180;
    CHECK(a == Approx(9.81 * (std::sin(th) - mu * std::cos(th))).epsilon(0.01));
    CHECK(sim.wallContacts() == 2);
  }
}

TEST_CASE("a rod dropped flat lands on two contacts and does not spin", "[dem][rods]") {
  Props m;
  Simulation sim(makeScene(sceneJson(m, kR, 10.0, 1, {"gravity", "friction", "contact_damping"}, {plane("floor", {0, 0, 0}, {0, 0, 1})}, 0.05)), namedEffects());
  place(sim.particles(), 0, {0.0, 0.0, 3 * kR}, {1, 0, 0});
  restart(sim);
  std::size_t most = 0;
  for (int s = 0; s < 60000; ++s) {
    sim.advance();
    most = std::max(most, sim.wallContacts());
  }
  const Particles& p = sim.particles();
  CHECK(most == 2);
  CHECK(sim.wallContacts() == 2);
  CHECK(norm(p.omega(0)) < 1e-9);
  CHECK(std::abs(p.az[0]) < 1e-12);  // still flat
}

TEST_CASE("an isolated colliding rod pair conserves momentum and angular momentum", "[dem][rods][oracle]") {
  Props m;
  Simulation sim(makeScene(sceneJson(m, kR, 8.0, 2, {"friction", "contact_damping"})), namedEffects());
  place(sim.particles(), 0, {0, 0, 0}, {1, 0.2, 0.1}, {0.05, 0, 0}, {0, 3, 1});
  place(sim.particles(), 1, {8 * kR, 3 * kR, 0.5 * kR}, {0.3, 1, -0.2}, {-0.05, 0, 0}, {-2, 0, 4});
  restart(sim);
  const Vec3 P0 = totalMomentum(sim.particles()), L0 = totalAngularMomentum(sim.particles());
  std::size_t touched = 0;
  for (int s = 0; s < 20000; ++s) {
    sim.advance();
    touched += sim.pairContacts();
  }
  REQUIRE(touched > 10);  // they did collide
  const Vec3 P = totalMomentum(sim.particles()), L = totalAngularMomentum(sim.particles());
  const double pscale = sim.particles().mass[0] * 0.05;
  CHECK(norm(P - P0) < 1e-12 * pscale);
  INFO("dL " << norm(L - L0) << " L0 " << norm(L0) << " scale " << pscale * kR << " dP " << norm(P - P0));
  CHECK(norm(L - L0) < 1e-10 * (norm(L0) + pscale * kR));
}

TEST_CASE("without damping the energy of colliding rods stays bounded", "[dem][rods][oracle]") {
  Props m;
  m.friction = 0;
  nlohmann::json j = sceneJson(m, kR, 6.0, 12, {"friction"},
                               {plane("x0", {-0.02, 0, 0}, {1, 0, 0}), plane("x1", {0.02, 0, 0}, {-1, 0, 0}),
                                plane("y0", {0, -0.02, 0}, {0, 1, 0}), plane("y1", {0, 0.02, 0}, {0, -1, 0}),
                                plane("z0", {0, 0, -0.02}, {0, 0, 1}), plane("z1", {0, 0, 0.02}, {0, 0, -1})},
                               0.02);
  j["particles"][0]["region"] = {{"box", {{"min", {-0.02, -0.02, -0.02}}, {"max", {0.02, 0.02, 0.02}}}}};
  Simulation sim(makeScene(j), namedEffects());
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0, 0.2);
  for (std::size_t i = 0; i < sim.particles().size(); ++i) {
    sim.particles().setVelocity(i, {g(rng), g(rng), g(rng)});
    sim.particles().setOmega(i, {50 * g(rng), 50 * g(rng), 50 * g(rng)});
  }
  restart(sim);
  const double E0 = sim.kineticEnergy();
  std::size_t contacts = 0;
  double worst = 0;
  for (int s = 0; s < 100000; ++s) {
    sim.advance();
    contacts += sim.pairContacts() + sim.wallContacts();
    if (sim.pairContacts() + sim.wallContacts() == 0) worst = std::max(worst, std::abs(sim.kineticEnergy() / E0 - 1));
  }
  INFO("contact-steps " << contacts << ", worst energy error between contacts " << worst);
  REQUIRE(contacts > 1000);
  CHECK(worst < 2e-3);
}

TEST_CASE("force and torque are continuous as a rod turns through parallel", "[dem][rods]") {
  Props m;
  Simulation sim(makeScene(sceneJson(m, kR, 10.0, 2, {"friction", "contact_damping"})), namedEffects());
  const double h = 9 * kR, delta = 0.05 * kR;
  Vec3 F_prev, T_prev;
  double F_max = 0, T_max = 0, dF = 0, dT = 0;
  bool first = true;
  for (int k = -400; k <= 400; ++k) {
    const double th = k * 0.025 * std::numbers::pi / 180;  // -10° .. 10°
    // Rod 1 on top of rod 0, shifted along it by h/2, turned by θ about the vertical.
    place(sim.particles(), 0, {0, 0, 0}, {1, 0, 0});
    place(sim.particles(), 1, {h / 2, 0, 2 * kR - delta}, {std::cos(th), std::sin(th), 0});
    restart(sim);
    const Vec3 F{sim.particles().fx[1], sim.particles().fy[1], sim.particles().fz[1]};
    const Vec3 T{sim.particles().tx[0], sim.particles().ty[0], sim.particles().tz[0]};
    if (!first) {
      dF = std::max(dF, norm(F - F_prev));
      dT = std::max(dT, norm(T - T_prev));
    }
    first = false;
    F_prev = F;
    T_prev = T;
    F_max = std::max(F_max, norm(F));
    T_max = std::max(T_max, norm(T));
  }
  INFO("largest step in force " << dF / F_max << ", in torque " << dT / T_max << " of the largest value, per 0.025°");
  REQUIRE(F_max > 0);
  CHECK(dF < 0.01 * F_max);
  CHECK(dT < 0.02 * T_max);
}

TEST_CASE("a floor made of two triangles acts exactly as the analytic plane", "[dem][walls]") {
  const auto dir = std::filesystem::temp_directory_path() / "needle-mesh-plane";
  std::filesystem::create_directories(dir);
  const double s = 0.05;
  writeStlAscii(dir / "floor.stl", {{Vec3{-s, -s, 0}, Vec3{s, -s, 0}, Vec3{s, s, 0}}, {Vec3{-s, -s, 0}, Vec3{s, s, 0}, Vec3{-s, s, 0}}});
  Props m;
  auto run = [&](const nlohmann::json& floor) {
    Simulation sim(makeScene(sceneJson(m, kR, 6.0, 1, {"gravity", "friction", "contact_damping"}, {floor}, 0.05)), namedEffects());
    // Off the diagonal seam of the mesh, tilted, spinning, moving sideways.
    place(sim.particles(), 0, {0.011, -0.004, 6 * kR}, {1, 0.3, 0.5}, {0.02, 0.01, -0.05}, {1, -2, 3});
    restart(sim);
    for (int k = 0; k < 30000; ++k) sim.advance();
    return sim.particles().position(0);
  };
  const Vec3 a = run(plane("floor", {0, 0, 0}, {0, 0, 1}));
  const Vec3 b = run({{"name", "floor"}, {"type", "mesh"}, {"material", "p"}, {"stl", (dir / "floor.stl").string()}});
  CHECK(norm(a - b) < 1e-12);
  CHECK(a.z < 3 * kR);  // it did land
}
