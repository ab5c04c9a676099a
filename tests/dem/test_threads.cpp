// Threads: bit-identical results for one, two and three threads, the team step's barrier and
// its errors, thread ranges and shares, the deferred closing kick, the columns' page offsets.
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
    long long sorts = 0;
    double energy = 0;
    for (int run = 1; run <= 4; ++run) {
      const int t = run == 4 ? 2 : run;
      omp_set_num_threads(t);
      // The rods are also renumbered in space every 100 steps (neighbor.sort_every), which must
      // not depend on the number of threads either.
      nlohmann::json j = boxScene(count, aspect, 1, height);
      if (aspect > 1) j["neighbor"] = {{"sort_every", 100}};
      Simulation sim(makeScene(j), namedEffects());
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
      sorts += sim.sorts();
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
    if (aspect > 1) CHECK(sorts >= 4 * 3);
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
  Simulation sim(makeScene(boxScene(1500, 1.0, 1, 0.05)), namedEffects());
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
        Simulation sim(makeScene(boxScene(count, aspect, 1, 0.3)), namedEffects());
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
