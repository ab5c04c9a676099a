// The engine: the neighbour list against brute force, results independent of the number of
// threads, checkpoint and restart continuing the same trajectory, only named effects built,
// frames that VTK-style readers parse, and bad scenes refused clearly.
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
#include "dem/sim/Runner.hpp"
#include "dem/parallel/SpinBarrier.hpp"
#include "support/RunCommand.hpp"

namespace fs = std::filesystem;
using namespace needle;
using namespace needle::dem;
using namespace needle::dem::test;

namespace {
// A box of mixed rods falling under gravity onto a floor, inside four walls.
nlohmann::json boxScene(long count, double aspect, long steps, double height = 0.08) {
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

std::vector<double> state(const Particles& p) {
  std::vector<double> s;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (double v : {p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i], p.wx[i], p.wy[i], p.wz[i], p.qw[i], p.qx[i]}) s.push_back(v);
  return s;
}
}  // namespace

TEST_CASE("plane walls give the same bits from their near particles' vectorised loop as from scanning every particle", "[dem][walls]") {
  // The near particles' contacts run in one vectorised loop (PlaneContacts); with the near lists
  // invalidated every step the walls scan every particle, one contact at a time (wallContact).
  // Spheres and rods (two ends each) thrown at the floor and the side walls, with friction and
  // damping: the same particles and wall forces, bit for bit, on one thread and on two.
  for (double aspect : {1.0, 5.0}) {
    for (int t = 1; t <= 2; ++t) {
      omp_set_num_threads(t);
      const long count = aspect == 1.0 ? 1500 : 300;
      Simulation near(makeScene(boxScene(count, aspect, 1, 0.03))), scan(makeScene(boxScene(count, aspect, 1, 0.03)));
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

TEST_CASE("the neighbour list holds exactly the pairs within the skin", "[dem][neighbor]") {
  // And counts those of them apart at the build (what the adaptive skin weighs), on one thread
  // and, from 1,200 particles, on two.
  for (const auto& [aspect, count] : {std::pair{1.0, 600L}, std::pair{4.0, 600L}, std::pair{10.0, 600L}, std::pair{6.0, 1200L}}) {
    for (int threads : {1, 2}) {
      omp_set_num_threads(threads);
      Simulation sim(makeScene(boxScene(count, aspect, 1)));
      for (int s = 0; s < 300; ++s) sim.advance();
      // Pressed to a fifth of their heights, so that many pairs overlap: listed, not apart.
      Particles& p = sim.particles();
      for (double& z : p.z) z *= 0.2;
      NeighborList& nl = sim.neighbors();
      nl.build(p);
      std::vector<std::pair<long long, long long>> listed;
      for (std::size_t k = 0; k < nl.pairs(); ++k) {
        const long long a = p.id[nl.first_[k]], b = p.id[nl.second_[k]];
        listed.emplace_back(std::min(a, b), std::max(a, b));
      }
      std::sort(listed.begin(), listed.end());
      std::size_t apart = 0;
      for (std::size_t i = 0; i < p.size(); ++i)
        for (std::size_t j = i + 1; j < p.size(); ++j) {
          const SegmentPair s = closestPoints(p.position(i), p.axis(i), p.half[i], p.position(j), p.axis(j), p.half[j]);
          const double d = norm(s.p1 - s.p2), touch = p.radius[i] + p.radius[j];
          apart += d >= touch && d < touch + nl.skin();
        }
      INFO("aspect ratio " << aspect << ", " << threads << " thread(s): " << listed.size() << " pairs, " << apart << " apart");
      CHECK(listed == nl.bruteForcePairs(p));
      CHECK(!listed.empty());
      CHECK(nl.apartAtBuild() == apart);
      CHECK(apart > 0);
      CHECK(apart < listed.size());
    }
  }
  omp_set_num_threads(2);
}

TEST_CASE("the adaptive skin finds the least cost of builds and listed pairs", "[dem][neighbor]") {
  // The cost model AdaptiveSkin is derived from, played out: ends moving u per step, so a list
  // with skin s lasts floor(s / 2u) steps, and rho·s listed pairs apart. Per step it costs
  // kappa / T(s) + A(s) (in pair checks), least at s* = sqrt(2 u kappa / rho). Starting from
  // either end of the range, the skins the rule chooses build after build reach s*.
  const std::size_t particles = 1000;
  const double kappa = AdaptiveSkin::kBuildChecksPerParticle * particles, rho = 1e7;  // pairs per metre of skin
  const AdaptiveSkin rule{1e-4, 2e-3};
  for (double u : {1e-6, 1e-5, 5e-5}) {
    const double best = std::sqrt(2 * u * kappa / rho);
    for (double skin : {rule.least, rule.most}) {
      for (int build = 0; build < 40; ++build) {
        const long lifetime = std::max(1L, static_cast<long>(skin / (2 * u)));
        skin = rule.next(skin, lifetime, static_cast<std::size_t>(rho * skin), particles);
      }
      INFO("u = " << u << " m/step: s* = " << best << " m, chosen " << skin << " m");
      CHECK(skin == Approx(best).epsilon(0.03));
      CHECK(skin >= rule.least);
    }
  }
  // Outside the range it stays at the bound: a calm bed at the least, a fast one at the most.
  CHECK(rule.next(1e-3, 1000000, 100000, particles) == rule.least);
  CHECK(rule.next(1e-3, 1, 10, particles) == rule.most);
  CHECK(rule.next(1e-3, 5, 0, particles) == rule.most);  // a list with no pair apart: the skin costs nothing
  // Who gets it: rods by default, spheres when the scene names it, neither with a fixed skin.
  nlohmann::json spheres = boxScene(50, 1.0, 1), rods = boxScene(50, 4.0, 1);
  CHECK_FALSE(Simulation(makeScene(spheres)).adaptiveSkin());
  CHECK(Simulation(makeScene(spheres)).neighbors().skin() == Approx(0.2e-3));
  CHECK(Simulation(makeScene(rods)).adaptiveSkin());
  spheres["neighbor"] = {{"skin", "adaptive"}};
  rods["neighbor"] = {{"skin", 0.3e-3}};
  const Simulation adaptive_spheres(makeScene(spheres)), fixed_rods(makeScene(rods));
  REQUIRE(adaptive_spheres.adaptiveSkin());
  CHECK(adaptive_spheres.adaptiveSkin()->least == Approx(0.2e-3));
  CHECK(adaptive_spheres.neighbors().skin() == Approx(1e-3));  // from its largest
  CHECK_FALSE(fixed_rods.adaptiveSkin());
  CHECK(fixed_rods.neighbors().skin() == 0.3e-3);
}

TEST_CASE("an adaptive skin shrinks in a settled rod bed and changes nothing but the work", "[dem][neighbor]") {
  // A pair whose cores are apart adds nothing to either particle, and the touching pairs are
  // summed in pair order whatever else is listed, so a list of a smaller skin must give the same
  // bits, as long as it misses no pair that comes to touch. The default (adaptive) skin against
  // a fixed one of 0.5 d, its largest, on rods of AR 6 falling into the box and settling there,
  // while a lid comes down slowly and stops on the bed's top: its near list keeps the particles
  // within 0.5 d, for as long as it moves less than that less half the skin in use.
  // (Across thread counts: "results are bit-identical for one, two and three threads".)
  nlohmann::json scene = boxScene(400, 6.0, 1, 0.03);
  scene["walls"].push_back(plane("lid", {0, 0, 0.031}, {0, 0, -1}));
  nlohmann::json fixed = scene;
  fixed["neighbor"] = {{"skin", 1e-3}};
  Simulation adaptive(makeScene(scene)), reference(makeScene(fixed));
  REQUIRE(adaptive.neighbors().skin() == reference.neighbors().skin());
  std::size_t contacts = 0, pairs_least = 0;
  double least = adaptive.neighbors().skin();
  int pressed[2] = {0, 0};     // steps each lid has touched the bed
  double pushed[2] = {0, 0};  // the sum of its force over the steps, N
  for (int s = 0; s < 14000; ++s) {
    int k = 0;
    for (Simulation* sim : {&adaptive, &reference}) {
      Wall* lid = sim->wall("lid");
      if (s == 0) lid->setVelocity({0, 0, -0.12});  // a millimetre in 480 steps: at the bed's top near step 11,000
      if (norm(lid->force()) > 0 && ++pressed[k] == 50) lid->setVelocity({});
      sim->advance();
      pushed[k] += norm(lid->force());
      ++k;
    }
    contacts += adaptive.pairContacts();
    if (adaptive.neighbors().skin() < least) least = adaptive.neighbors().skin(), pairs_least = adaptive.neighbors().pairs();
  }
  INFO("skin 1 mm -> " << least << " m with " << pairs_least << " pairs listed; the fixed skin lists "
                       << reference.neighbors().pairs() << "; builds " << adaptive.neighbors().builds() << " against "
                       << reference.neighbors().builds() << "; the lid pressed for " << pressed[0] << " steps, "
                       << pushed[0] << " N summed over them");
  CHECK(least < 0.3e-3);  // it shrank, to near its least (0.2 mm)
  CHECK(adaptive.neighbors().pairs() < reference.neighbors().pairs());
  CHECK(contacts > 14000 * 400 / 2);  // on average, a contact for each particle from half-way
  CHECK(pressed[0] > 50);
  CHECK(pressed[0] == pressed[1]);
  CHECK(pushed[0] > 0);
  CHECK(pushed[0] == pushed[1]);
  CHECK(state(adaptive.particles()) == state(reference.particles()));
}

TEST_CASE("a rod pair that does not touch holds no tangential spring", "[dem][neighbor]") {
  // The rod kernel clears the springs of a pair whose cores are apart only if it touched the
  // step before; that is enough only while no slot keeps a spring after it stops touching.
  // Rods of AR 4 and 10 thrown about in the box, spinning, meeting at every angle: after every
  // step, each slot whose touching bit is clear has a zero spring.
  for (double aspect : {4.0, 10.0}) {
    Simulation sim(makeScene(boxScene(400, aspect, 1)));
    // Random velocities of a few m/s: the rods collide with each other and the walls at once.
    std::mt19937_64 rng(11);
    std::normal_distribution<double> g(0.0, 3.0);
    Particles& q = sim.particles();
    for (std::size_t i = 0; i < q.size(); ++i) {
      q.vx[i] = g(rng), q.vy[i] = g(rng), q.vz[i] = g(rng);
      q.setOmega(i, {100 * g(rng), 100 * g(rng), 100 * g(rng)});
    }
    std::size_t checked = 0, touching = 0;
    for (int s = 0; s < 600; ++s) {
      sim.advance();
      const NeighborList& nl = sim.neighbors();
      for (std::size_t k = 0; k < nl.pairs(); ++k)
        for (int slot = 0; slot < 3; ++slot) {
          const double* xi = nl.spring(k, slot);
          if (!xi) continue;
          if (nl.touching_[k] & (1 << slot)) {
            ++touching;
            continue;
          }
          ++checked;
          INFO("AR " << aspect << ", step " << s << ", pair " << k << ", slot " << slot);
          REQUIRE((xi[0] == 0.0 && xi[1] == 0.0 && xi[2] == 0.0));
        }
    }
    INFO("AR " << aspect);
    CHECK(touching > 1000);
    CHECK(checked > 10000);
  }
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
    Simulation sim(makeScene(j));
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
    Simulation sim(makeScene(j));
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

TEST_CASE("results are bit-identical for one, two and three threads", "[dem][threads]") {
  // Above the parallel thresholds, with the closing kick deferred as the Runner runs: two
  // threads take each step in one parallel region from 1,000 particles (the team step; not more
  // threads than cores), and the steps whose moves call for a rebuild finish as separate stages.
  // Three threads on this two-core machine still split the pairs three ways, so particles near
  // the range boundaries have pairs in two or three ranges. The fourth run is two threads again,
  // stepping as the Runner does (advanceWhile: the team steps in one region, with reads of the
  // state between them).
  for (const auto& [aspect, count, height] : {std::tuple{1.0, 4200, 0.05}, std::tuple{6.0, 2500, 0.3}}) {
    std::vector<double> results[4];
    long long rebuilds[4] = {};
    double skins[4] = {};
    std::size_t contacts = 0, walls_pressed = 0;
    double energy = 0;
    for (int run = 1; run <= 4; ++run) {
      const int t = run == 4 ? 2 : run;
      omp_set_num_threads(t);
      Simulation sim(makeScene(boxScene(count, aspect, 1, height)));
      // Random velocities of a metre per second: many pairs collide within the run.
      std::mt19937_64 rng(7);
      std::normal_distribution<double> g(0.0, 1.0);
      Particles& q = sim.particles();
      for (std::size_t i = 0; i < q.size(); ++i) q.vx[i] = g(rng), q.vy[i] = g(rng), q.vz[i] = g(rng);
      sim.deferClosingKick(true);
      long long builds_before = sim.neighbors().builds();
      if (run < 4) {
        for (int s = 0; s < 400; ++s) {
          sim.advance();
          contacts += sim.pairContacts();
        }
      } else {
        int steps = 0;
        sim.advanceWhile([&] {
          contacts += sim.pairContacts();
          if (++steps % 100 == 50) {  // a read of the finished step, as the Runner's outputs
            sim.finishStep();
            energy += sim.kineticEnergy();
          }
          return steps < 400;
        });
      }
      sim.finishStep();
      rebuilds[run - 1] = sim.neighbors().builds() - builds_before;
      skins[run - 1] = sim.neighbors().skin();  // adaptive for the rods: the same choices
      results[run - 1] = state(sim.particles());
      // The walls' reactions too: all walls' blocks share one parallel region (applyWalls).
      for (const auto& w : sim.walls()) {
        const Vec3 f = w->force(), m = w->torque();
        results[run - 1].insert(results[run - 1].end(), {f.x, f.y, f.z, m.x, m.y, m.z});
        walls_pressed += norm2(f) > 0 ? 1 : 0;
      }
    }
    omp_set_num_threads(2);
    CHECK(energy > 0);
    INFO("aspect ratio " << aspect << ", pair contacts over the four runs " << contacts);
    CHECK(walls_pressed >= 4 * 2);  // at least two walls pressed on in each run
    CHECK(contacts > static_cast<std::size_t>(4 * 400 * count / 50));  // on average 1 particle in 25 touching
    CHECK(rebuilds[0] >= 5);  // steps of both kinds: rebuilding, and in one region
    CHECK(rebuilds[0] <= 200);
    CHECK(rebuilds[1] == rebuilds[0]);
    CHECK(rebuilds[3] == rebuilds[0]);
    CHECK(skins[1] == skins[0]);
    CHECK(skins[2] == skins[0]);
    CHECK(skins[3] == skins[0]);
    CHECK(results[0] == results[1]);
    CHECK(results[0] == results[2]);
    CHECK(results[0] == results[3]);
  }
}

TEST_CASE("an error between the team steps leaves their parallel region as an exception", "[dem][threads]") {
  // advanceWhile calls its driver on one thread inside the region: what it throws must reach the
  // caller (an exception out of an OpenMP region ends the program), and the run can go on after.
  omp_set_num_threads(2);
  Simulation sim(makeScene(boxScene(1500, 1.0, 1, 0.05)));
  sim.deferClosingKick(true);
  int steps = 0;
  CHECK_THROWS_WITH(sim.advanceWhile([&]() -> bool {
    if (++steps == 30) throw InputError("the driver's error");
    return true;
  }),
                    "the driver's error");
  CHECK(steps == 30);
  CHECK(sim.step() == 30);
  sim.advanceWhile([&] { return ++steps < 40; });
  CHECK(sim.step() == 40);
}

TEST_CASE("a step's closing half kick done with the next step's first half gives the same bits", "[dem]") {
  // Simulation::deferClosingKick (the Runner's mode): closeAndOpenStep in one pass against the
  // two halves in their own passes, spheres and AR 6 rods in motion (they collide and turn), on
  // one thread and on two. Also: the kinetic energy may not be read mid-step.
  for (const auto& [aspect, count] : {std::pair{1.0, 4500}, std::pair{6.0, 1500}}) {
    for (int threads : {1, 2}) {
      omp_set_num_threads(threads);
      std::vector<double> results[2];
      double energy[2] = {};
      for (int deferred = 0; deferred < 2; ++deferred) {
        Simulation sim(makeScene(boxScene(count, aspect, 1, 0.3)));
        std::mt19937_64 rng(11);
        std::normal_distribution<double> g(0.0, 1.0);
        Particles& q = sim.particles();
        for (std::size_t i = 0; i < q.size(); ++i) q.vx[i] = g(rng), q.vy[i] = g(rng), q.vz[i] = g(rng), q.Lx[i] = 0;
        sim.deferClosingKick(deferred == 1);
        for (int s = 0; s < 300; ++s) {
          sim.advance();
          CHECK(sim.stepFinished() == (deferred == 0));
          if (deferred) CHECK_THROWS_AS(sim.kineticEnergy(), std::logic_error);
          if (s % 100 == 99) sim.finishStep();  // a read between steps, as the Runner's outputs
        }
        sim.finishStep();
        CHECK(sim.stepFinished());
        energy[deferred] = sim.kineticEnergy();
        results[deferred] = state(sim.particles());
      }
      INFO("aspect ratio " << aspect << ", threads " << threads);
      CHECK(energy[0] > 0);
      CHECK(energy[0] == energy[1]);
      CHECK(results[0] == results[1]);
    }
  }
  omp_set_num_threads(2);
}

TEST_CASE("thread ranges split the particles into contiguous ranges of equal work", "[dem][threads]") {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 10.0);
  std::vector<double> work(10001);
  for (double& w : work) w = 1.0 + u(rng);
  double total = 0, most = 0;
  for (double w : work) total += w, most = std::max(most, w);
  for (int threads : {1, 2, 3, 7}) {
    ThreadRanges r;
    r.balance(work, threads);
    std::size_t next = 0;
    for (int t = 0; t < threads; ++t) {
      const auto [first, last] = r.of(t, threads, work.size());
      CHECK(first == next);  // contiguous, in order, covering every particle once
      next = last;
      double sum = 0;
      for (std::size_t i = first; i < last; ++i) sum += work[i];
      // Each boundary lies within half a particle's work of its target.
      CHECK(std::abs(sum - total / threads) <= most);
    }
    CHECK(next == work.size());
  }
  // Made for other counts, they give way to an even split.
  ThreadRanges r;
  r.balance(work, 2);
  CHECK(r.of(1, 3, 9000) == std::pair<std::size_t, std::size_t>{3000, 6000});
  CHECK(r.of(1, 2, 9000) == std::pair<std::size_t, std::size_t>{4500, 9000});
}

TEST_CASE("thread ranges follow the threads' shares, and the shares follow the threads' speeds", "[dem][threads]") {
  std::vector<double> work(9000, 2.0);
  // Ranges in proportion to given shares.
  ThreadRanges r;
  r.balance(work, 3, {0.5, 0.3, 0.2});
  CHECK(r.of(0, 3, 9000) == std::pair<std::size_t, std::size_t>{0, 4500});
  CHECK(r.of(1, 3, 9000) == std::pair<std::size_t, std::size_t>{4500, 7200});
  CHECK(r.of(2, 3, 9000) == std::pair<std::size_t, std::size_t>{7200, 9000});
  CHECK(r.rangeWork() == std::vector<double>{9000, 5400, 3600});
  // Thread 1 takes 1.4 times as long per unit of work as thread 0. Each update moves the shares
  // half way to those of the speeds measured, so they approach 1.4 : 1 geometrically; the ranges
  // are remade only when the shares moved by more than 1 % of an even share.
  ThreadShares s;
  CHECK(s.update({}, 2));  // new: even shares
  CHECK(s.shares() == std::vector<double>{0.5, 0.5});
  r.balance(work, 2, s.shares());
  int remade = 0;
  double made = 0.5;
  for (int call = 0; call < 20; ++call) {
    for (int t = 0; t < 2; ++t) {
      // What Clock adds for thread t's range: its work at the thread's speed.
      const double seconds = r.rangeWork()[t] * (t == 0 ? 1.0 : 1.4) * 1e-6;
      s.add(t, seconds);
    }
    if (s.update(r.rangeWork(), 2)) {
      ++remade;
      made = s.shares()[0];
      r.balance(work, 2, s.shares());
    }
  }
  const double fast = 1.4 / 2.4;
  CHECK(s.shares()[0] == Approx(fast).epsilon(0.01));
  CHECK(s.shares()[0] + s.shares()[1] == Approx(1.0).epsilon(1e-12));
  CHECK(remade >= 3);
  CHECK(remade < 20);  // not remade once settled
  const auto [first, last] = r.of(0, 2, 9000);
  CHECK(first == 0);
  CHECK(static_cast<double>(last) == Approx(9000 * made).margin(1.0));
  CHECK(made == Approx(fast).epsilon(0.01));
  // A thread far slower does not get all the work: shares stay within half and one and a half of an even share.
  ThreadShares q;
  q.update({}, 2);
  for (int call = 0; call < 20; ++call) {
    q.add(0, 1e-3);
    q.add(1, 1.0);
    q.update({1.0, 1.0}, 2);
  }
  CHECK(q.shares()[1] == Approx(0.25).epsilon(1e-9));
  CHECK(q.shares()[0] == Approx(0.75).epsilon(1e-9));
  // Without time for a thread (it ran no range) the shares stay as they were.
  q.add(0, 1e-3);
  CHECK_FALSE(q.update({1.0, 1.0}, 2));
  CHECK(q.shares()[1] == Approx(0.25).epsilon(1e-9));
}

TEST_CASE("the team step's spinning barrier holds every thread until all have arrived, round after round", "[dem][threads]") {
  // Each thread writes its slot for the round, waits, and reads every other slot: all must hold
  // this round's value (a thread let through early reads last round's). Then a second barrier,
  // so that no slot is overwritten while another thread still reads it. Test of the test: with
  // the waiters' loop removed, it failed within the first rounds.
  constexpr int kRounds = 20000;
  for (int threads : {2, 3}) {
    if (threads > std::max(2, omp_get_num_procs())) continue;  // spinning threads beyond the cores wait for their turn
    omp_set_num_threads(threads);
    SpinBarrier barrier;
    std::vector<long> slot(64 * threads, -1);  // a cache line per thread
    std::atomic<long> stale{0};
#pragma omp parallel
    {
      const int t = omp_get_thread_num(), team = omp_get_num_threads();
      for (long round = 0; round < kRounds; ++round) {
        slot[64 * t] = round;
        barrier.wait(team);
        for (int u = 0; u < team; ++u)
          if (slot[64 * u] != round) stale.fetch_add(1);
        barrier.wait(team);
      }
    }
    CHECK(stale.load() == 0);
  }
  omp_set_num_threads(2);
}

TEST_CASE("the particle columns start at different offsets within a page", "[dem]") {
  // Blocks this large come from mmap, all at the same page offset, unless StaggeredColumn places
  // them (see StaggeredColumns.hpp).
  Particles p;
  for (int i = 0; i < 20000; ++i) p.add(i + 1, 0, 1e-3, 4e-3, 1000, {1e-3 * i, 0, 0}, Quat{});
  std::set<std::uintptr_t> offsets;
  std::size_t columns = 0;
  for (const auto* c : {&p.x, &p.y, &p.z, &p.qw, &p.qx, &p.qy, &p.qz, &p.ax, &p.ay, &p.az, &p.vx, &p.vy, &p.vz, &p.Lx, &p.Ly, &p.Lz,
                        &p.wx, &p.wy, &p.wz, &p.fx, &p.fy, &p.fz, &p.tx, &p.ty, &p.tz, &p.radius, &p.length, &p.half, &p.mass,
                        &p.inv_axial, &p.inv_transverse}) {
    offsets.insert(reinterpret_cast<std::uintptr_t>(c->data()) % 4096);
    ++columns;
  }
  CHECK(offsets.size() == columns);
  CHECK(p.x[19999] == Approx(19.999));  // the columns hold what was put in
}

TEST_CASE("the pair kernel's contact sums by plane segment equal the sums over the recorded contacts", "[dem][threads][breakage]") {
  // What breakage's first stress bound reads per particle (the pair resultants, and the pair
  // and wall contacts summed by the segments of its planes), against the contact records
  // summed here, on one thread and on two.
  for (int t = 1; t <= 2; ++t) {
    omp_set_num_threads(t);
    nlohmann::json j = boxScene(1200, 6.0, 1, 0.08);  // above the parallel threshold
    j["effects"].push_back("breakage");
    j["materials"][0]["tensile_strength"] = 1e30;
    Simulation sim(makeScene(j));
    // Random velocities of a few m/s: the rods collide with each other and the walls at once.
    std::mt19937_64 rng(3);
    std::normal_distribution<double> g(0.0, 3.0);
    Particles& q = sim.particles();
    for (std::size_t i = 0; i < q.size(); ++i) q.vx[i] = g(rng), q.vy[i] = g(rng), q.vz[i] = g(rng);
    sim.setBreakageOn(true);
    for (int s = 0; s < 400; ++s) sim.advance();
    const Particles& p = sim.particles();
    const NeighborList& nl = sim.neighbors();
    const auto& by_segment = sim.kernel().segmentSums();
    const auto& sums = sim.kernel().pairSums();
    REQUIRE(by_segment.size() == kSegmentSums * p.size());
    REQUIRE(sim.kernel().segments != nullptr);
    const auto& segments = *sim.kernel().segments;
    std::vector<double> expected(kSegmentSums * p.size()), f_sum(p.size()), F(3 * p.size()), T(3 * p.size());
    std::size_t slots = 0;
    for (std::size_t k = 0; k < nl.pairs(); ++k)
      for (int slot = 0; slot < 3; ++slot) {
        if (!(nl.touching_[k] & (1 << slot))) continue;
        ++slots;
        const double* r = nl.record(k, slot);
        const Vec3 x{r[0], r[1], r[2]}, f{r[3], r[4], r[5]};
        for (const auto& [i, sign] : {std::pair{nl.first_[k], 1.0}, std::pair{nl.second_[k], -1.0}}) {
          f_sum[i] += norm(f);
          const Vec3 m = segments[i].addAt(&expected[kSegmentSums * i], p.position(i), p.axis(i), x, sign * f);
          for (int d = 0; d < 3; ++d) {
            F[3 * i + d] += sign * (d == 0 ? f.x : d == 1 ? f.y : f.z);
            T[3 * i + d] += d == 0 ? m.x : d == 1 ? m.y : m.z;
          }
        }
      }
    // The segment sums hold the wall contacts too.
    for (const WallContact& w : sim.wallContactRecord()) {
      f_sum[w.particle] += norm(w.force);
      segments[w.particle].addAt(&expected[kSegmentSums * w.particle], p.position(w.particle), p.axis(w.particle), w.point,
                                 w.force);
    }
    INFO(t << " thread(s), " << slots << " touching slots, " << sim.wallContactRecord().size() << " wall contacts");
    REQUIRE(slots > 200);
    REQUIRE(sim.wallContactRecord().size() > 10);
    // Breakage lists a particle's contacts through its incidence list or in one pass over all
    // pairs, by how many particles need them: the same contacts in the same order either way.
    BreakageEffect::WallContactsByParticle walls;
    BreakageEffect::indexWallContacts(sim, walls);
    REQUIRE(walls.contacts.size() > 10);
    BreakageEffect::ContactsByParticle all;
    BreakageEffect::gatherContacts(sim, walls, all);
    std::vector<AxialContact> own;
    for (std::size_t i = 0; i < p.size(); ++i) {
      BreakageEffect::contactsOf(sim, walls, i, own);
      const auto listed = all.of(i);
      REQUIRE(own.size() == listed.size());
      for (std::size_t c = 0; c < own.size(); ++c) {
        REQUIRE(norm(own[c].point - listed[c].point) == 0.0);
        REQUIRE(norm(own[c].force - listed[c].force) == 0.0);
      }
    }
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double scale = 1e-12 * (f_sum[i] + 1e-300), mscale = scale * (p.half[i] + p.radius[i]);
      REQUIRE(segments[i].count > 0);  // rods of AR 6 have planes
      for (std::size_t c = 0; c < kSegmentSums; ++c) {
        const std::size_t at = kSegmentSums * i + c, within = c % kSegmentStride;
        INFO("particle " << i << ", segment " << c / kSegmentStride << ", entry " << within);
        REQUIRE(std::abs(by_segment[at] - expected[at]) <= (within >= 3 ? mscale : scale));
      }
      for (int d = 0; d < 3; ++d) {
        REQUIRE(std::abs(sums[6 * i + d] - F[3 * i + d]) <= scale);
        REQUIRE(std::abs(sums[6 * i + 3 + d] - T[3 * i + d]) <= mscale);
      }
    }
  }
  omp_set_num_threads(2);
}

TEST_CASE("birth overlaps are visited only while a slot holds one, and skipping them changes nothing", "[dem][breakage]") {
  // Rods dropped into the box break on landing, and their daughters' contacts are born with
  // overlaps that relax as they part. The pair kernel visits the overlaps only while one is
  // held in its block of pairs (NeighborList::offsetsHeldIn): the same run with them visited at
  // every step must give the same particles bit for bit, and no step may skip a held overlap.
  nlohmann::json j = boxScene(200, 8.0, 1, 0.04);
  j["effects"].push_back("breakage");
  j["materials"][0]["tensile_strength"] = 1e4;  // Pa: about ten breaks while landing
  Simulation skipping(makeScene(j)), visiting(makeScene(j));
  skipping.setBreakageOn(true);
  visiting.setBreakageOn(true);
  int held = 0, free = 0, partly = 0;  // partly: steps with some blocks of pairs flagged, not all
  for (int s = 0; s < 900; ++s) {
    visiting.neighbors().setOffsetsHeld(true);
    skipping.advance();
    visiting.advance();
    const NeighborList& nl = skipping.neighbors();
    std::size_t unflagged = 0, flagged_blocks = 0, blocks = (nl.pairs() + NeighborList::kOffsetBlock - 1) / NeighborList::kOffsetBlock;
    for (std::size_t k = 0; k < nl.pairs(); ++k) {
      const double* off = &nl.offset_[3 * k];
      if ((off[0] != 0 || off[1] != 0 || off[2] != 0) && !nl.offsetsHeldIn(k / NeighborList::kOffsetBlock)) ++unflagged;
    }
    for (std::size_t b = 0; b < blocks; ++b) flagged_blocks += nl.offsetsHeldIn(b);
    INFO("step " << s);
    REQUIRE(unflagged == 0);
    (nl.offsetsHeld() ? held : free) += 1;
    partly += flagged_blocks > 0 && flagged_blocks < blocks;
  }
  const Particles &a = skipping.particles(), &b = visiting.particles();
  INFO(a.size() - 200 << " breaks; " << held << " steps holding overlaps (" << partly << " in some blocks only), " << free
                      << " without");
  REQUIRE(a.size() >= 205);
  CHECK(held > 0);
  CHECK(partly > 0);
  CHECK(free > 0);
  REQUIRE(a.size() == b.size());
  CHECK(a.x == b.x);
  CHECK(a.y == b.y);
  CHECK(a.z == b.z);
  CHECK(a.wx == b.wx);
}

TEST_CASE("a birth overlap ends when its rods part, end to end too", "[dem][breakage]") {
  // Two collinear rods tip to tip whose contact holds its whole overlap as a birth overlap (as a
  // break's daughters' contacts may: Breakage.cpp), moving apart along their axis. Once their
  // caps part, no overlap may be left: a stale one would take from the pair's next contact and
  // keep the kernel visiting overlaps at every step. End to end, the centres are exactly as far
  // apart as the bounding spheres allow, which a distance test on the centres misses.
  Props m;
  nlohmann::json j = sceneJson(m, 1e-3, 10.0, 2, {"breakage"});
  j["materials"][0]["tensile_strength"] = 1e12;
  Simulation sim(makeScene(j));
  const double R = 1e-3, h = sim.particles().half[0], overlap = 0.05 * R;
  place(sim.particles(), 0, {0, 0, 0}, {1, 0, 0}, {-0.01, 0, 0});
  place(sim.particles(), 1, {2 * h + 2 * R - overlap, 0, 0}, {1, 0, 0}, {0.01, 0, 0});
  sim.particlesChanged();
  NeighborList& nl = sim.neighbors();
  REQUIRE(nl.pairs() == 1);
  const Particles& p = sim.particles();
  const std::uint32_t a = nl.first_[0], b = nl.second_[0];
  const ContactSlots cs = capsuleSlots(p.position(a), p.axis(a), p.half[a], R, p.position(b), p.axis(b), p.half[b], R);
  for (int slot = 0; slot < 3; ++slot)
    if (cs.weight[slot] > 0 && cs.delta[slot] > 0) nl.offset_[slot] = cs.delta[slot];
  REQUIRE(std::any_of(nl.offset_.begin(), nl.offset_.end(), [](double d) { return d > 0; }));
  nl.setOffsetsHeld(true);
  sim.computeForces();
  for (int s = 0; s < 3000; ++s) sim.advance();
  const double gap = std::abs(p.x[1] - p.x[0]) - p.half[0] - p.half[1] - 2 * R;
  INFO("gap between the caps " << gap << " m");
  REQUIRE(gap > 0.1 * R);
  REQUIRE(nl.pairs() == 1);  // still listed: the overlaps below are the pair's
  CHECK(std::all_of(nl.offset_.begin(), nl.offset_.end(), [](double d) { return d == 0; }));
  CHECK_FALSE(nl.offsetsHeld());
}

namespace {
// The scene run through in `dir`/full, and run in `dir`/part, stopped after `stop_after`
// steps (as SIGTERM would) and resumed from its checkpoint: the two finished runs.
std::pair<RunSummary, RunSummary> runStoppedAndResumed(const Scene& scene, const fs::path& dir, long stop_after) {
  fs::remove_all(dir);
  const char* argv[] = {"test"};
  const Provenance prov("test", 1, argv);
  RunOptions full;
  full.out = dir / "full";
  const RunSummary a = runScene(scene, full, prov);
  REQUIRE_FALSE(a.interrupted);
  RunOptions part;
  part.out = dir / "part";
  part.stop_after_steps = stop_after;
  const RunSummary b = runScene(scene, part, prov);
  REQUIRE(b.interrupted);
  CHECK_FALSE(fs::exists(dir / "part" / "dem.h5"));  // nothing that looks finished
  REQUIRE(fs::exists(b.checkpoint));
  RunOptions resume;
  resume.out = dir / "part";
  resume.restart = b.checkpoint;
  const RunSummary c = runScene(scene, resume, prov);
  REQUIRE_FALSE(c.interrupted);
  CHECK_FALSE(fs::exists(c.checkpoint));  // a finished run removes its checkpoint
  return {a, c};
}
}  // namespace

TEST_CASE("a run stopped and restarted from its checkpoint continues the same trajectory", "[dem][restart]") {
  nlohmann::json j = boxScene(300, 5.0, 600);
  j["phases"] = {{{"name", "fall"}, {"steps", 300}}, {{"name", "more"}, {"steps", 300}}};
  j["output"] = {{"series_every", 50}, {"snapshot_every", 200}};
  // Stopped mid-phase at a step with no output due: the step's closing half kick, which the
  // Runner leaves to the next step (Simulation::deferClosingKick), is done before the checkpoint.
  const auto [a, c] = runStoppedAndResumed(makeScene(j), fs::temp_directory_path() / "needle-restart", 263);
  h5::Reader ra(a.dem_h5), rc(c.dem_h5);
  for (const char* col : {"/series/time", "/series/kinetic_energy", "/series/n_contacts"}) {
    INFO(col);
    CHECK(ra.doubles(col) == rc.doubles(col));
  }
  CHECK(ra.doubles("/snapshots/snapshot_000000600/position") == rc.doubles("/snapshots/snapshot_000000600/position"));
}

TEST_CASE("a run stopped while its adaptive skin shrinks resumes with the same skins", "[dem][restart][neighbor]") {
  // The skin does not change the trajectory (see "an adaptive skin shrinks ..."), so only the
  // skins themselves show whether the checkpoint kept the skin and when its list was built.
  nlohmann::json j = boxScene(400, 6.0, 14000, 0.03);
  j["output"] = {{"series_every", 100}};
  const auto [a, c] = runStoppedAndResumed(makeScene(j), fs::temp_directory_path() / "needle-restart-skin", 9001);
  h5::Reader ra(a.dem_h5), rc(c.dem_h5);
  const auto skin = ra.doubles("/series/neighbor_skin"), step = ra.doubles("/series/step");
  REQUIRE(skin.size() == step.size());
  // Still shrinking at the stop: the skins differ before it and after it.
  const std::size_t at = static_cast<std::size_t>(std::find(step.begin(), step.end(), 9000.0) - step.begin());
  REQUIRE(at + 1 < skin.size());
  INFO("skin at steps 8000, 9000, 10000 and the end: " << skin[at - 10] << ", " << skin[at] << ", " << skin[at + 10] << ", "
                                                       << skin.back() << " m");
  REQUIRE(skin[at - 10] > skin[at]);
  REQUIRE(skin[at] > skin.back());
  CHECK(rc.doubles("/series/neighbor_skin") == skin);
  CHECK(ra.doubles("/series/kinetic_energy") == rc.doubles("/series/kinetic_energy"));
}

TEST_CASE("a run stopped while a lid presses the bed resumes on the same trajectory", "[dem][restart][walls]") {
  // A lid moving down into a bed of rods: the resumed run makes the walls' near lists from the
  // loaded state (Runner), and a contact they missed would change the trajectory. Also 1,200
  // spheres, enough that two threads take the team step (one region per step).
  omp_set_num_threads(2);
  for (const auto& [count, aspect, height] : {std::tuple{300L, 5.0, 0.02}, std::tuple{1200L, 1.0, 0.01}}) {
    INFO(count << " particles of aspect ratio " << aspect);
    nlohmann::json j = boxScene(count, aspect, 1, height);
    j["walls"].push_back(plane("lid", {0, 0, height + 0.0002}, {0, 0, -1}));
    j["phases"] = {{{"name", "press"}, {"steps", 600}, {"walls", {{"lid", {{"velocity", {0.0, 0.0, -0.5}}}}}}}};
    j["output"] = {{"series_every", 50}, {"snapshot_every", 600}};
    const auto [a, c] = runStoppedAndResumed(makeScene(j), fs::temp_directory_path() / "needle-restart-lid", 250);
    h5::Reader ra(a.dem_h5), rc(c.dem_h5);
    const auto lid = ra.doubles("/walls/lid/force_z");
    const auto contacts = ra.doubles("/series/n_contacts");
    INFO("lid force at the end " << lid.back() << " N, " << contacts.back() << " pair contacts");
    REQUIRE(std::abs(lid.back()) > 0);  // it pressed
    REQUIRE(contacts.back() > 0);
    for (const char* col : {"/series/kinetic_energy", "/series/n_contacts", "/walls/lid/force_z"}) {
      INFO(col);
      CHECK(ra.doubles(col) == rc.doubles(col));
    }
    CHECK(ra.doubles("/snapshots/snapshot_000000600/position") == rc.doubles("/snapshots/snapshot_000000600/position"));
  }
}

TEST_CASE("a run stopped in a breakage phase resumes with breakage on and the same events", "[dem][restart][breakage]") {
  // Rods dropped into the box break on landing; the run stops mid-way through the breakage
  // phase. The phase start (which turns breakage on) is not run again on the resume, so the
  // resumed run must take the phase's state from the checkpoint.
  nlohmann::json j = boxScene(200, 8.0, 1, 0.04);
  j["effects"].push_back("breakage");
  j["materials"][0]["tensile_strength"] = 1e4;  // Pa: 11 breaks, at steps 352 to 790
  j["phases"] = {{{"name", "fall"}, {"steps", 200}}, {{"name", "land"}, {"steps", 600}, {"breakage", true}}};
  j["output"] = {{"series_every", 50}, {"histogram_every", 100}};
  // Tested every step, and every third (the stop at step 400 falls between two tests).
  for (const long every : {1L, 3L}) {
    INFO("breakage tested every " << every << " steps");
    j["breakage"] = {{"test_every", every}};
    const auto [a, c] = runStoppedAndResumed(makeScene(j), fs::temp_directory_path() / ("needle-restart-breakage-" + std::to_string(every)), 400);
    h5::Reader ra(a.dem_h5), rc(c.dem_h5);
    const auto steps = ra.doubles("/events/step");
    INFO(steps.size() << " events");
    REQUIRE(std::count_if(steps.begin(), steps.end(), [](double s) { return s <= 400; }) > 0);
    REQUIRE(std::count_if(steps.begin(), steps.end(), [](double s) { return s > 400; }) > 0);  // after the stop
    for (double s : steps) CHECK(std::fmod(s, static_cast<double>(every)) == 0.0);
    for (const char* col : {"/events/step", "/events/parent_id", "/events/sigma_max", "/series/kinetic_energy"}) {
      INFO(col);
      CHECK(ra.doubles(col) == rc.doubles(col));
    }
    // The phase's wall time counts both runs' parts, not the resumed run's clock less the first's.
    for (double secs : rc.doubles("/phases/wall_seconds")) CHECK(secs > 0);
  }
}

TEST_CASE("only the effects a scene names are built", "[dem][effects]") {
  Props m;
  Simulation bare(makeScene(sceneJson(m, 1e-3, 1.0, 2, nlohmann::json::array())));
  CHECK(bare.builtEffects().empty());
  CHECK(bare.walls().empty());
  CHECK_FALSE(bare.kernel().friction);
  // No gravity named: a particle at rest stays at rest.
  for (int s = 0; s < 100; ++s) bare.advance();
  CHECK(bare.particles().vz[0] == 0.0);
  CHECK(bare.timings().body == Approx(0.0).margin(1e-3));
  Simulation full(makeScene(sceneJson(m, 1e-3, 1.0, 2, {"gravity", "friction", "contact_damping"}, {plane("floor", {0, 0, 0}, {0, 0, 1})})));
  const auto e = full.builtEffects();
  CHECK(e == std::vector<std::string>{"gravity", "friction", "contact_damping", "wall:floor"});
}

TEST_CASE("VTP frames carry the OVITO spherocylinder arrays as inline base64", "[dem][output]") {
  Props m;
  Simulation sim(makeScene(sceneJson(m, 1e-3, 10.0, 3, nlohmann::json::array())));
  const fs::path f = fs::temp_directory_path() / "needle-frame" / "f.vtp";
  writeVtpFrame(f, sim.particles(), 0.5);
  std::ifstream in(f);
  const std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const char* name : {"\"id\"", "\"radius\"", "\"shapex\"", "\"shapey\"", "\"shapez\"", "\"tensor\"", "\"v\"", "\"omega\""})
    CHECK(xml.find(std::string("Name=") + name) != std::string::npos);
  CHECK(xml.find("format=\"binary\"") != std::string::npos);
  CHECK(xml.find("appended") == std::string::npos);
  CHECK(xml.find("NumberOfPoints=\"3\"") != std::string::npos);
  // base64 of "Man" is "TWFu" (RFC 4648).
  CHECK(base64("Man", 3) == "TWFu");
}

TEST_CASE("needle-dem refuses bad scenes clearly and writes nothing", "[dem][cli]") {
  const fs::path dir = fs::temp_directory_path() / "needle-dem-bad";
  fs::remove_all(dir);
  fs::create_directories(dir);
  Props m;
  auto refuse = [&](const std::string& name, nlohmann::json scene, const std::vector<std::string>& parts) {
    const fs::path file = dir / (name + ".json");
    scene["output"] = {{"folder", (dir / (name + "-out")).string()}};
    std::ofstream(file) << scene.dump();
    const auto r = needle::test::runCommand(std::string(NEEDLE_DEM_EXE) + " run " + file.string());
    INFO(name << ": " << r.output);
    CHECK(r.status == 2);
    for (const auto& p : parts) CHECK_THAT(r.output, Catch::Contains(p));
    CHECK_FALSE(fs::exists(dir / (name + "-out") / "dem.h5"));
  };
  const nlohmann::json good = sceneJson(m, 1e-3, 5.0, 10, {"gravity"});
  {
    auto s = good;
    s["colour"] = "red";
    refuse("unknown-key", s, {"unknown-key.json", "/colour", "unknown key"});
  }
  {
    auto s = good;
    s["effects"] = {"gravity", "magnetism"};
    refuse("unknown-effect", s, {"/effects/1", "unknown effect \"magnetism\""});
  }
  {
    auto s = good;
    s["particles"][0]["radius"] = -1;
    refuse("negative-radius", s, {"/particles/0/radius", "must be > 0"});
  }
  {
    auto s = good;
    s["particles"][0]["aspect_ratio"] = {{"form", "gaussian"}, {"mean", 5}, {"sd", 0}};
    refuse("zero-sd", s, {"/particles/0/aspect_ratio/sd", "must be > 0"});
  }
  {
    auto s = good;
    s["interactions"] = nlohmann::json::array();
    refuse("missing-pair", s, {"/interactions", "no entry for materials \"p\" and \"p\""});
  }
  {
    auto s = good;
    s["particles"][0]["count"] = 100000;
    s["particles"][0]["region"] = {{"box", {{"min", {0, 0, 0}}, {"max", {0.01, 0.01, 0.01}}}}};
    refuse("too-many", s, {"/particles/0/region", "could place only"});
  }
  {
    auto s = good;
    s["walls"] = {{{"name", "blade"}, {"type", "mesh"}, {"material", "p"}, {"stl", "nothere.stl"}}};
    refuse("missing-stl", s, {"/walls/0/stl", "nothere.stl\": file not found"});
  }
  {
    auto s = good;
    s["phases"] = {{{"name", "spin"}, {"steps", 10}, {"walls", {{"impeller", {{"rotate", {{"rpm", 45}}}}}}}}};
    refuse("unknown-wall", s, {"/phases/0/walls/impeller", "no wall named"});
  }
  {
    auto s = good;
    s["effects"] = {"gravity", "breakage"};
    s["breakage"] = {{"test_every", 0}};
    refuse("test-every-zero", s, {"/breakage/test_every", "integer >= 1"});
  }
  {
    auto s = good;
    s["neighbor"] = {{"skin", "auto"}};
    refuse("skin-word", s, {"/neighbor/skin", "must be one of \"adaptive\", got \"auto\""});
  }
  std::ofstream(dir / "broken.json") << "{ \"seed\": 1,, }";
  const auto r = needle::test::runCommand(std::string(NEEDLE_DEM_EXE) + " validate " + (dir / "broken.json").string());
  CHECK(r.status == 2);
  CHECK_THAT(r.output, Catch::Contains("broken.json: line 1") && Catch::Contains("not valid JSON"));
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

TEST_CASE("a rod pair holds what its contacts need: end springs only where the rods may turn parallel", "[dem][neighbor][memory]") {
  // Rods thrown at random at 1 m/s through each other: end contacts (slots 1 and 2) must find a
  // spring wherever they arise (the kernel throws otherwise), while most pairs hold only the
  // closest-point spring. Without breakage there are no birth overlaps, and one thread holds
  // no incidence lists or per-pair results.
  omp_set_num_threads(1);
  Simulation sim(makeScene(boxScene(1500, 10.0, 1, 0.3)));
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  Particles& q = sim.particles();
  for (std::size_t i = 0; i < q.size(); ++i) q.vx[i] = g(rng), q.vy[i] = g(rng), q.vz[i] = g(rng);
  std::size_t end_contacts = 0, held = 0, pairs = 0;
  for (int s = 0; s < 600; ++s) {
    REQUIRE_NOTHROW(sim.advance());
    const NeighborList& nl = sim.neighbors();
    for (std::size_t k = 0; k < nl.pairs(); ++k) {
      end_contacts += (nl.touching_[k] & 6) != 0;
      held += nl.end_slots_[k] != NeighborList::kNoEnds;
    }
    pairs += nl.pairs();
  }
  omp_set_num_threads(2);
  const NeighborList& nl = sim.neighbors();
  INFO("pair-steps with end contacts " << end_contacts << ", with end springs " << held << " of " << pairs);
  CHECK(end_contacts > 100);
  CHECK(held < pairs / 3);
  CHECK(nl.offset_.empty());
  CHECK(nl.incidence_.empty());
  CHECK(nl.force_.empty());
  // What the list holds, exactly: per pair two indices, one spring, its end-spring place and its
  // touching flags; per held pair two more springs; per particle both segment ends and its id.
  std::size_t ends = 0;
  for (std::uint32_t e : nl.end_slots_) ends += e != NeighborList::kNoEnds;
  const std::size_t P = nl.pairs(), n = q.size();
  CHECK(nl.bytes() == P * (2 * 4 + 3 * 8 + 4 + 1) + ends * 6 * 8 + n * (6 * 8 + 8));
  // With breakage named the list keeps a birth overlap per slot, and a flag per block of pairs
  // (whether it holds one); recording, each held slot's contact (6 doubles, as the springs).
  nlohmann::json j = boxScene(1500, 10.0, 1, 0.3);
  j["effects"].push_back("breakage");
  Simulation breakable(makeScene(j));
  breakable.setBreakageOn(true);
  omp_set_num_threads(1);
  breakable.advance();
  omp_set_num_threads(2);
  const NeighborList& bl = breakable.neighbors();
  const std::size_t bP = bl.pairs();
  REQUIRE(bP > NeighborList::kOffsetBlock);
  CHECK(bl.offset_.size() == 3 * bP);
  CHECK(bl.contacts_.size() == 2 * bl.xi_.size());
  CHECK(bl.bytes() == capacityBytes(bl.first_, bl.second_, bl.xi_, bl.end_slots_, bl.touching_, bl.incidence_, bl.start_, bl.force_,
                                        bl.torque_first_, bl.torque_second_) +
                          bP * 3 * 8 + (bP + NeighborList::kOffsetBlock - 1) / NeighborList::kOffsetBlock + bl.xi_.size() * 2 * 8 +
                          breakable.particles().size() * (6 * 8 + 8));
}
