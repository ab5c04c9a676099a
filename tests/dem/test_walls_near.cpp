// Walls that visit only their near particles: the same bits as a scan of every particle
// (planes, cylinders, a turning mesh), and wall histories only for the particles touching.
#include <catch2/catch.hpp>

#include <omp.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <tuple>

#include "common/errors/InputError.hpp"
#include "common/hdf5/H5File.hpp"
#include "dem/DemTestSupport.hpp"
#include "dem/breakage/Breakage.hpp"
#include "dem/contact/CapsuleContacts.hpp"
#include "dem/walls/EndHistories.hpp"
#include "dem/output/Frames.hpp"
#include "dem/parallel/ThreadShares.hpp"
#include "dem/run/Runner.hpp"
#include "dem/parallel/SpinBarrier.hpp"
#include "support/RunCommand.hpp"

namespace fs = std::filesystem;
using namespace needle;
using namespace needle::dem;
using namespace needle::dem::test;

TEST_CASE("plane walls give the same bits from their near particles' vectorised loop as from scanning every particle", "[dem][walls]") {
  // The near particles' contacts run in one vectorised loop (PlaneContacts); with the near lists
  // invalidated every step the walls scan every particle, one contact at a time (wallContact).
  // Spheres and rods (two ends each) thrown at the floor and the side walls, with friction and
  // damping: the same particles and wall forces, bit for bit, on one thread and on two.
  for (double aspect : {1.0, 5.0}) {
    for (int t = 1; t <= 2; ++t) {
      omp_set_num_threads(t);
      const long count = aspect == 1.0 ? 1500 : 300;
      Simulation near(makeScene(boxScene(count, aspect, 1, 0.03)), namedEffects()), scan(makeScene(boxScene(count, aspect, 1, 0.03)), namedEffects());
      std::mt19937_64 rng(7);
      std::normal_distribution<double> g(0.0, 0.5);
      for (Simulation* sim : {&near, &scan}) {
        Particles& q = sim->particles();
        rng.seed(7);
        for (std::size_t i = 0; i < q.size(); ++i) q.vx[i] = g(rng), q.vy[i] = g(rng), q.vz[i] = g(rng) - 0.5;
      }
      std::size_t contacts = 0;
      for (int s = 0; s < 400; ++s) {
        for (auto& w : scan.walls()) w->resize(scan.particles().size());  // invalidates the near list
        near.advance();
        scan.advance();
        contacts += near.wallContacts();
      }
      INFO("aspect " << aspect << ", " << t << " thread(s), " << contacts << " wall contact-steps");
      CHECK(contacts > 2000);
      CHECK(state(near.particles()) == state(scan.particles()));
      for (std::size_t w = 0; w < near.walls().size(); ++w) {
        CHECK(near.walls()[w]->force().x == scan.walls()[w]->force().x);
        CHECK(near.walls()[w]->force().z == scan.walls()[w]->force().z);
      }
    }
  }
  omp_set_num_threads(2);
}

TEST_CASE("analytic walls that visit only their near particles compute what a full scan does", "[dem][walls]") {
  // Rods fall into a drum (cylinder) onto a floor while a lid comes down fast enough to travel
  // past its allowance (its reach less half the skin) between neighbour builds. The reference
  // run makes every wall scan all particles every step (resize() forgets the near lists); the near lists may only
  // skip particles that cannot touch, so both runs must agree bit for bit.
  nlohmann::json j = boxScene(800, 4.0, 1, 0.06);
  j["walls"].push_back({{"name", "drum"}, {"type", "cylinder"}, {"material", "p"}, {"axis_point", {0.0, 0.0, 0.0}},
                        {"axis", {0.0, 0.0, 1.0}}, {"radius", 0.032}, {"inside", true}});
  j["walls"].push_back(plane("lid", {0, 0, 0.09}, {0, 0, -1}));
  std::vector<double> results[2];
  std::size_t wall_contacts[2] = {0, 0};
  for (int full_scan = 0; full_scan < 2; ++full_scan) {
    Simulation sim(makeScene(j), namedEffects());
    Wall* lid = sim.wall("lid");
    lid->setVelocity({0, 0, -5.0});  // a skin (1 mm) in 11 steps: it reaches the bed between builds
    for (int s = 0; s < 1500; ++s) {
      if (s == 372) lid->setVelocity({});  // pressed into the top layer
      if (full_scan)
        for (auto& w : sim.walls()) w->resize(sim.particles().size());
      sim.advance();
      wall_contacts[full_scan] += sim.wallContacts();
    }
    results[full_scan] = state(sim.particles());
    if (!full_scan) CHECK(sim.neighbors().builds() > 3);
  }
  INFO("wall contacts over the run: " << wall_contacts[0]);
  CHECK(wall_contacts[0] > 1000);
  CHECK(wall_contacts[0] == wall_contacts[1]);
  CHECK(results[0] == results[1]);
}

TEST_CASE("a turning mesh that visits only its near particles computes what a full scan does", "[dem][walls]") {
  // Rods at rest in a drum, without gravity, at the height of the shipped blade, which turns
  // at 60 rad/s: nothing moves until the blade comes, so no neighbour build refreshes its near
  // list before it has travelled past its allowance (its reach less half the skin, 0.5 mm at
  // first: its tip does in 10 steps) and
  // reaches the first rod.
  Props m;
  nlohmann::json j = sceneJson(m, 1e-3, 4.0, 40, {"friction", "contact_damping"},
                               {plane("floor", {0, 0, 0}, {0, 0, 1}),
                                {{"name", "drum"}, {"type", "cylinder"}, {"material", "p"}, {"axis_point", {0.0, 0.0, 0.0}},
                                 {"axis", {0.0, 0.0, 1.0}}, {"radius", 0.05}, {"inside", true}},
                                {{"name", "blade"}, {"type", "mesh"}, {"material", "p"},
                                 {"stl", std::string(NEEDLE_SOURCE_DIR) + "/data/meshes/impeller-small.stl"},
                                 {"axis_point", {0.0, 0.0, 0.0}}, {"axis", {0.0, 0.0, 1.0}}}},
                               0.2);
  // Ahead of the blade (it turns +x towards +y), more than a skin from it at the start.
  j["particles"][0]["region"] = {{"box", {{"min", {0.005, 0.01, 0.0}}, {"max", {0.03, 0.03, 0.014}}}}};
  std::vector<double> results[2];
  std::size_t wall_contacts[2] = {0, 0};
  double blade_force[2] = {0, 0};
  for (int full_scan = 0; full_scan < 2; ++full_scan) {
    Simulation sim(makeScene(j), namedEffects());
    sim.wall("blade")->setRotation(60.0);
    for (int s = 0; s < 1500; ++s) {
      if (full_scan)
        for (auto& w : sim.walls()) w->resize(sim.particles().size());
      sim.advance();
      wall_contacts[full_scan] += sim.wallContacts();
    }
    results[full_scan] = state(sim.particles());
    blade_force[full_scan] = norm(sim.wall("blade")->force());
  }
  INFO("wall contacts over the run: " << wall_contacts[0] << ", blade force at the end " << blade_force[0] << " N");
  CHECK(wall_contacts[0] > 1000);
  CHECK(blade_force[0] > 0);
  CHECK(wall_contacts[0] == wall_contacts[1]);
  CHECK(results[0] == results[1]);
}

TEST_CASE("wall histories cost memory only for the particles touching the wall", "[dem][walls][memory]") {
  const std::size_t n = 100000;
  EndHistories h;
  h.resize(n);
  const std::size_t empty = h.bytes();
  CHECK(empty < 4 * n + 1000 * sizeof(std::vector<double>));  // a 4-byte index per particle
  // Ten touching particles spread over the blocks: one entry each.
  for (std::size_t k = 0; k < 10; ++k) {
    EndHistories::Entry& e = h.at(k * 9973);
    e.xi[1] = 1.0 + static_cast<double>(k);
    e.offset[1] = 1e-6;
  }
  CHECK(h.bytes() - empty < 10 * 2 * sizeof(EndHistories::Entry) + 1000);
  // A contact that ends frees its entry for the next one in the same block.
  h.clear(0);
  CHECK_FALSE(h.has(0));
  CHECK(h.at(1).xi[1] == 0.0);  // reused, and zeroed
  // The checkpoint is dense and round-trips.
  std::vector<double> a, b;
  h.save(a);
  const double* in = a.data();
  EndHistories g;
  g.load(in);
  CHECK(in == a.data() + a.size());
  g.save(b);
  CHECK(a == b);
  CHECK(g.has(9973));
  CHECK(g.at(9973 * 3).xi[1] == 4.0);
  CHECK_FALSE(g.has(1));  // all zero: not restored as an entry
}
