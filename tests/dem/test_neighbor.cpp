// The neighbour list: exactly the pairs within the skin, the adaptive skin's choice and that
// it changes nothing but the work, and what a rod pair holds (springs only where needed).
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

TEST_CASE("the neighbour list holds exactly the pairs within the skin", "[dem][neighbor]") {
  // And counts those of them apart at the build (what the adaptive skin weighs), on one thread
  // and, from 1,200 particles, on two.
  for (const auto& [aspect, count] : {std::pair{1.0, 600L}, std::pair{4.0, 600L}, std::pair{10.0, 600L}, std::pair{6.0, 1200L}}) {
    for (int threads : {1, 2}) {
      omp_set_num_threads(threads);
      Simulation sim(makeScene(boxScene(count, aspect, 1)), namedEffects());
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

TEST_CASE("the neighbour list holds exactly the pairs within the skin of rods of many lengths", "[dem][neighbor]") {
  // The search looks for each pair from its particle of the larger reach R + h: spheres, short
  // and long rods mixed (reaches tied and not, the longer of a pair at the lower index and at
  // the higher), in a box crowded enough that most particles have partners, on one thread and two.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  Particles p;
  for (int k = 0; k < 3000; ++k) {
    const double R = k % 5 == 0 ? 0.6e-3 : 1e-3, L = k % 7 == 0 ? 2 * R : 2 * R * (1 + 14 * u(rng) * u(rng));
    const Quat q = normalized(Quat{u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5});
    p.add(k + 1, 0, R, k % 11 == 0 ? 2 * R * 8 : L, 1500.0, {0.08 * u(rng), 0.08 * u(rng), 0.03 * u(rng)}, q);
  }
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    NeighborList nl(0.5e-3, 3, true);
    nl.build(p);
    std::vector<std::pair<long long, long long>> listed;
    for (std::size_t k = 0; k < nl.pairs(); ++k) {
      CHECK(nl.first_[k] < nl.second_[k]);
      if (k > 0) CHECK(std::pair{nl.first_[k - 1], nl.second_[k - 1]} < std::pair{nl.first_[k], nl.second_[k]});
      listed.emplace_back(p.id[nl.first_[k]], p.id[nl.second_[k]]);
    }
    INFO(threads << " thread(s): " << listed.size() << " pairs");
    CHECK(listed.size() > 3000);
    CHECK(listed == nl.bruteForcePairs(p));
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
  const Simulation adaptive_spheres(makeScene(spheres), namedEffects()), fixed_rods(makeScene(rods), namedEffects());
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
  Simulation adaptive(makeScene(scene), namedEffects()), reference(makeScene(fixed), namedEffects());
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
    Simulation sim(makeScene(boxScene(400, aspect, 1)), namedEffects());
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
          const double* xi = nl.history().spring(k, slot);
          if (!xi) continue;
          if (nl.history().touching[k] & (1 << slot)) {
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

TEST_CASE("a rod pair holds what its contacts need: end springs only where the rods may turn parallel", "[dem][neighbor][memory]") {
  // Rods thrown at random at 1 m/s through each other: end contacts (slots 1 and 2) must find a
  // spring wherever they arise (the kernel throws otherwise), while most pairs hold only the
  // closest-point spring. Without breakage there are no birth overlaps, and one thread holds
  // no incidence lists.
  omp_set_num_threads(1);
  Simulation sim(makeScene(boxScene(1500, 10.0, 1, 0.3)), namedEffects());
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  Particles& q = sim.particles();
  for (std::size_t i = 0; i < q.size(); ++i) q.vx[i] = g(rng), q.vy[i] = g(rng), q.vz[i] = g(rng);
  std::size_t end_contacts = 0, held = 0, pairs = 0;
  for (int s = 0; s < 600; ++s) {
    REQUIRE_NOTHROW(sim.advance());
    const NeighborList& nl = sim.neighbors();
    for (std::size_t k = 0; k < nl.pairs(); ++k) {
      end_contacts += (nl.history().touching[k] & 6) != 0;
      held += nl.history().end_slots[k] != ContactHistory::kNoEnds;
    }
    pairs += nl.pairs();
  }
  omp_set_num_threads(2);
  const NeighborList& nl = sim.neighbors();
  INFO("pair-steps with end contacts " << end_contacts << ", with end springs " << held << " of " << pairs);
  CHECK(end_contacts > 100);
  CHECK(held < pairs / 3);
  CHECK(nl.history().offset.empty());
  CHECK(nl.incidence_.empty());
  // What the list holds, exactly: per pair two indices, one spring, its end-spring place and its
  // touching flags; per held pair two more springs; per particle both segment ends and its id.
  std::size_t ends = 0;
  for (std::uint32_t e : nl.history().end_slots) ends += e != ContactHistory::kNoEnds;
  const std::size_t P = nl.pairs(), n = q.size();
  CHECK(nl.bytes() == P * (2 * 4 + 3 * 8 + 4 + 1) + ends * 6 * 8 + n * (6 * 8 + 8));
  // With breakage named the list keeps a birth overlap per slot, and a flag per block of pairs
  // (whether it holds one); recording, each held slot's contact (6 doubles, as the springs).
  nlohmann::json j = boxScene(1500, 10.0, 1, 0.3);
  j["effects"].push_back("breakage");
  Simulation breakable(makeScene(j), namedEffects());
  breakageOf(breakable).setOn(breakable, true);
  omp_set_num_threads(1);
  breakable.advance();
  omp_set_num_threads(2);
  const NeighborList& bl = breakable.neighbors();
  const std::size_t bP = bl.pairs();
  REQUIRE(bP > ContactHistory::kOffsetBlock);
  CHECK(bl.history().offset.size() == 3 * bP);
  CHECK(bl.history().records.size() == 2 * bl.history().xi.size());
  const ContactHistory& bh = bl.history();
  CHECK(bl.bytes() == capacityBytes(bl.first_, bl.second_, bh.xi, bh.end_slots, bh.touching, bl.incidence_, bl.start_) +
                          bP * 3 * 8 + (bP + ContactHistory::kOffsetBlock - 1) / ContactHistory::kOffsetBlock + bl.history().xi.size() * 2 * 8 +
                          breakable.particles().size() * (6 * 8 + 8));
}

TEST_CASE("a split takes the daughters into the list in place: every pair a search finds, the same bits as a rebuild",
          "[dem][neighbor][breakage]") {
  // Two identical runs of a settling rod bed with breakage; every 40th rod is split at one of
  // its planes. One run keeps the list the split gave (NeighborList::split), the other rebuilds
  // it from scratch at once, as it did before the list could take splits: the trajectories must
  // stay the same bit for bit, since a valid list holds every touching pair and the pairs are
  // visited in (first, second) order either way.
  nlohmann::json j = boxScene(1500, 10.0, 1, 0.3);
  j["effects"].push_back("breakage");
  j["materials"][0]["tensile_strength"] = 1e12;  // only the splits below
  omp_set_num_threads(1);
  Simulation in_place(makeScene(j), namedEffects()), rebuilt(makeScene(j), namedEffects());
  auto splitSome = [](Simulation& sim) {
    std::vector<BreakageEffect::Break> breaks;
    const Particles& p = sim.particles();
    for (std::size_t i = 0; i < p.size(); i += 40) {
      const auto planes = breakagePlanes(p.radius[i], p.half[i], p.radius[i]);
      if (!planes.empty()) breaks.push_back({i, planes[planes.size() / 3], 0, 0, 1});
    }
    REQUIRE(breaks.size() > 10);
    breakageOf(sim).applyBreaks(sim, breaks);
  };
  for (Simulation* sim : {&in_place, &rebuilt}) {
    breakageOf(*sim).setOn(*sim, true);
    for (int s = 0; s < 300; ++s) sim->advance();
    sim->neighbors().build(sim->particles(), sim->step());  // so that the search below is the oracle
  }
  const std::size_t pairs_before = in_place.neighbors().pairs();
  const long long builds = in_place.neighbors().builds();
  splitSome(in_place);
  splitSome(rebuilt);
  rebuilt.particlesChanged();
  CHECK(in_place.neighbors().builds() == builds);  // no search
  // The daughters' reference ends are where they are now (the list was built just before).
  CHECK_FALSE(in_place.neighbors().movedHalfSkin(in_place.particles(), 0, in_place.particles().size()));
  CHECK(in_place.neighbors().pairs() > pairs_before);
  // Every pair within the skin now is listed (the daughters' capsules lie inside their parents').
  const NeighborList& nl = in_place.neighbors();
  const Particles& p = in_place.particles();
  std::set<std::pair<long long, long long>> listed;
  for (std::size_t k = 0; k < nl.pairs(); ++k) {
    REQUIRE(nl.first_[k] < nl.second_[k]);
    if (k > 0) REQUIRE(std::make_pair(nl.first_[k - 1], nl.second_[k - 1]) < std::make_pair(nl.first_[k], nl.second_[k]));
    listed.insert({std::min(p.id[nl.first_[k]], p.id[nl.second_[k]]), std::max(p.id[nl.first_[k]], p.id[nl.second_[k]])});
  }
  std::size_t missing = 0;
  for (const auto& pair : nl.bruteForcePairs(p)) missing += !listed.count(pair);
  CHECK(missing == 0);
  for (int s = 0; s < 600; ++s) {
    in_place.advance();
    rebuilt.advance();
  }
  omp_set_num_threads(2);
  CHECK(in_place.particles().size() == rebuilt.particles().size());
  CHECK(state(in_place.particles()) == state(rebuilt.particles()));
  CHECK(in_place.pairContacts() == rebuilt.pairContacts());
}
