// Renumbering the particles in space (SpatialOrder, Simulation's sorts at neighbour builds):
// the order itself, the neighbour list's histories under a renumbering, and trajectories that
// do not depend on it.
#include <catch2/catch.hpp>

#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <map>
#include <random>

#include "dem/DemTestSupport.hpp"
#include "dem/neighbor/SpatialOrder.hpp"
#include "dem/walls/Stl.hpp"

namespace fs = std::filesystem;
using namespace needle;
using namespace needle::dem;
using namespace needle::dem::test;

namespace {
// The scene's particles given random velocities of about `speed` (m/s) each way, so that many
// pairs touch and part within a few hundred steps.
Simulation shakenBed(nlohmann::json j, double speed = 1.0) {
  Simulation sim(makeScene(j), namedEffects());
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0.0, speed);
  Particles& q = sim.particles();
  for (std::size_t i = 0; i < q.size(); ++i) q.vx[i] = g(rng), q.vy[i] = g(rng), q.vz[i] = g(rng);
  return sim;
}

// Each particle's state (state(): position, velocity, angular velocity, two quaternion
// components) by its id.
std::map<long long, std::vector<double>> stateById(const Particles& p) {
  std::map<long long, std::vector<double>> out;
  const std::vector<double> s = state(p);
  const std::size_t w = s.size() / std::max<std::size_t>(1, p.size());
  for (std::size_t i = 0; i < p.size(); ++i) out[p.id[i]].assign(s.begin() + w * i, s.begin() + w * (i + 1));
  return out;
}
}  // namespace

TEST_CASE("the spatial order lists every particle once, in slabs across the bed's longest extent", "[dem][neighbor]") {
  nlohmann::json j = sceneJson(Props{}, 1e-3, 1.0, 600, nlohmann::json::array());
  j["particles"][0]["region"] = {{"box", {{"min", {0.0, 0.0, 0.0}}, {"max", {0.02, 0.2, 0.05}}}}};  // longest along y
  Simulation sim(makeScene(j));
  const Particles& p = sim.particles();
  const double bin = 0.01;
  const std::vector<std::uint32_t> order = spatialOrder(p, bin);
  REQUIRE(order.size() == p.size());
  std::vector<std::uint32_t> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t k = 0; k < sorted.size(); ++k) REQUIRE(sorted[k] == k);
  double lo = p.y[0];
  for (std::size_t i = 0; i < p.size(); ++i) lo = std::min(lo, p.y[i]);
  auto slab = [&](std::uint32_t i) { return std::floor((p.y[i] - lo) / bin); };
  long back = 0;  // steps from one particle to the next that go back a slab
  for (std::size_t k = 1; k < order.size(); ++k) back += slab(order[k]) < slab(order[k - 1]);
  CHECK(back == 0);
  // The first half of the order lies in the lower half of the slabs (a thread's range).
  const double mid = slab(order[order.size() / 2]);
  for (std::size_t k = 0; k < order.size() / 2; ++k) CHECK(slab(order[k]) <= mid);
}

TEST_CASE("a renumbered neighbour list keeps every pair's history under the same two particles", "[dem][neighbor]") {
  // Rods in the box, shaken until many pairs touch, then renumbered as a sort does. Breakage is
  // named (with rods too strong to break) so that the list keeps birth overlaps. Every slot a
  // pair holds is then given a history of its own (springs, touching bits, overlaps), so that
  // each one's path through the renumbering shows, the end slots of nearly parallel rods too.
  nlohmann::json j = boxScene(600, 6.0, 1, 0.04);
  j["effects"].push_back("breakage");
  Simulation sim = shakenBed(j);
  for (int s = 0; s < 1500; ++s) sim.advance();
  Particles& p = sim.particles();
  NeighborList& nl = sim.neighbors();
  REQUIRE(nl.builtFor(p));
  REQUIRE(nl.hasOffsets());
  ContactHistory& h = nl.history();
  std::size_t ends = 0;
  for (std::size_t k = 0; k < nl.pairs(); ++k) {
    const bool has_ends = h.spring(k, 1) != nullptr;
    ends += has_ends;
    h.touching[k] = static_cast<std::uint8_t>(has_ends ? 1 + (k % 7) : k % 2);
    for (int slot = 0; slot < 3; ++slot) {
      if (double* x = h.spring(k, slot))
        for (int c = 0; c < 3; ++c) x[c] = 1e-6 * static_cast<double>(k) + 1e-9 * (3 * slot + c + 1);
      h.offset[3 * k + slot] = 1e-7 * static_cast<double>(k) + 1e-10 * (slot + 1);
    }
  }
  INFO(nl.pairs() << " pairs, " << ends << " holding end slots");
  REQUIRE(ends > 10);
  // Each pair's history as it is with the smaller id first: its springs turned round
  // (negated, the end slots swapped where the axes are opposed: ContactHistory::turnedRound)
  // where the list has the larger id first. Keyed by the two ids.
  struct Held {
    std::uint8_t touching;
    std::vector<double> springs, offsets;
    bool operator==(const Held&) const = default;
  };
  auto held = [&](long long& larger_first) {
    std::map<std::pair<long long, long long>, Held> out;
    const ContactHistory& h = nl.history();
    larger_first = 0;
    for (std::size_t k = 0; k < nl.pairs(); ++k) {
      const std::uint32_t i = nl.first_[k], j = nl.second_[k];
      const bool turned = p.id[i] > p.id[j];
      const bool opposed = p.ax[i] * p.ax[j] + p.ay[i] * p.ay[j] + p.az[i] * p.az[j] < 0;
      Held e{h.touching[k], {}, {&h.offset[3 * k], &h.offset[3 * k] + 3}};
      for (int slot = 0; slot < 3; ++slot)
        if (const double* x = h.spring(k, slot))
          for (int c = 0; c < 3; ++c) e.springs.push_back(turned ? -x[c] : x[c]);
      if (turned && opposed) {
        if (e.springs.size() == 9) std::swap_ranges(e.springs.begin() + 3, e.springs.begin() + 6, e.springs.begin() + 6);
        std::swap(e.offsets[1], e.offsets[2]);
        const std::uint8_t t = e.touching;
        e.touching = static_cast<std::uint8_t>((t & 1) | ((t & 2) << 1) | ((t & 4) >> 1));
      }
      larger_first += turned;
      out[{std::min(p.id[i], p.id[j]), std::max(p.id[i], p.id[j])}] = e;
    }
    return out;
  };
  long long turned_before = 0, turned_after = 0;
  const auto before = held(turned_before);
  const std::vector<std::uint32_t> order = spatialOrder(p, 0.01);
  p.permute(order);
  nl.renumber(p, order);
  const auto after = held(turned_after);
  for (std::size_t k = 0; k < nl.pairs(); ++k) {
    REQUIRE(nl.first_[k] < nl.second_[k]);
    if (k > 0) REQUIRE(std::pair{nl.first_[k - 1], nl.second_[k - 1]} < std::pair{nl.first_[k], nl.second_[k]});
  }
  // Many pairs changed which particle comes first (a bed poured in random order).
  INFO(turned_before << " pairs with the larger id first before, " << turned_after << " after");
  CHECK(turned_after > turned_before + 100);
  CHECK(after == before);
}

TEST_CASE("particles renumbered in space at every rebuild follow the trajectory they follow unsorted", "[dem][neighbor]") {
  // Spheres: a pair's force is the same, up to rounding, whichever particle comes first, so the
  // two runs differ only by the order in which each particle's forces are summed. A piece of
  // state left behind by a renumbering (a wall's or a pair's spring, a force) would show as a
  // difference many orders of magnitude larger.
  // Every kind of wall keeps per-particle springs: the floor is a mesh, the box's corners are
  // cut by a drum.
  const fs::path stl = fs::temp_directory_path() / "needle-sort-floor.stl";
  const double s = 0.05;
  writeStlAscii(stl, {{Vec3{-s, -s, 0}, Vec3{s, -s, 0}, Vec3{s, s, 0}}, {Vec3{-s, -s, 0}, Vec3{s, s, 0}, Vec3{-s, s, 0}}});
  std::map<long long, std::vector<double>> runs[2];
  long long sorts[2] = {};
  std::size_t wall_contacts = 0;
  for (int sorted = 0; sorted < 2; ++sorted) {
    nlohmann::json j = boxScene(1500, 1.0, 1, 0.03);
    j["walls"][0] = {{"name", "floor"}, {"type", "mesh"}, {"material", "p"}, {"stl", stl.string()}};
    j["walls"].push_back({{"name", "drum"}, {"type", "cylinder"}, {"material", "p"}, {"axis_point", {0.0, 0.0, 0.0}},
                          {"axis", {0.0, 0.0, 1.0}}, {"radius", 0.039}, {"inside", true}});
    j["particles"][0]["region"]["box"] = {{"min", {-0.027, -0.027, 0.0}}, {"max", {0.027, 0.027, 0.03}}};
    j["neighbor"] = {{"sort_every", sorted ? 1 : 0}};
    Simulation sim = shakenBed(j);
    for (int s = 0; s < 400; ++s) sim.advance();
    sim.finishStep();
    sorts[sorted] = sim.sorts();
    runs[sorted] = stateById(sim.particles());
    for (const auto& w : sim.walls()) wall_contacts += norm2(w->force()) > 0;
  }
  CHECK(sorts[0] == 0);
  CHECK(sorts[1] >= 5);
  CHECK(wall_contacts >= 2 * 3);  // at least three walls pressed on in each run
  REQUIRE(runs[0].size() == runs[1].size());
  double worst = 0;
  for (const auto& [id, s] : runs[0]) {
    const std::vector<double>& t = runs[1].at(id);
    for (std::size_t c = 0; c < 3; ++c) worst = std::max(worst, std::abs(s[c] - t[c]));
  }
  INFO("largest difference of a centre " << worst << " m, sorts " << sorts[1]);
  CHECK(worst < 1e-12);
}

TEST_CASE("rods that break, renumbered in space at every rebuild, break as they do unsorted", "[dem][neighbor][breakage]") {
  // Rods given small random velocities in the box break as they land (as in the restart test).
  // Renumbering turns round about half the pairs; for rods crossing at an angle their forces are
  // the same up to rounding (rods near parallel, whose end slots would differ, do not meet here
  // in so few steps). So the sorted run must break the same rods at the same steps, its plane
  // segments, strengths and wall histories following the particles. The daughters' ids are
  // given in the order the particles are stored (BreakageEffect::applyBreaks), which the sort
  // changes, so the runs are compared by what they hold, not by id: the breaks' steps and
  // lengths, and the particles' centres, each list in sorted order.
  std::vector<std::array<double, 3>> centres[2];
  std::vector<std::pair<long long, double>> breaks[2];
  long long sorts[2] = {};
  for (int sorted = 0; sorted < 2; ++sorted) {
    nlohmann::json j = boxScene(200, 8.0, 1, 0.04);
    j["effects"].push_back("breakage");
    j["materials"][0]["tensile_strength"] = 1e4;  // Pa
    j["neighbor"] = {{"sort_every", sorted ? 1 : 0}};
    Simulation sim = shakenBed(j, 0.1);
    BreakageEffect& b = breakageOf(sim);
    for (int s = 0; s < 200; ++s) sim.advance();
    b.setOn(sim, true);
    for (int s = 0; s < 600; ++s) sim.advance();
    sim.finishStep();
    sorts[sorted] = sim.sorts();
    const Particles& p = sim.particles();
    for (std::size_t i = 0; i < p.size(); ++i) centres[sorted].push_back({p.x[i], p.y[i], p.z[i]});
    std::sort(centres[sorted].begin(), centres[sorted].end());
    for (const BreakEvent& e : b.events()) breaks[sorted].emplace_back(e.step, e.parent_length);
    std::sort(breaks[sorted].begin(), breaks[sorted].end());
  }
  CHECK(sorts[0] == 0);
  CHECK(sorts[1] >= 5);
  INFO(breaks[0].size() << " breaks");
  CHECK(breaks[0].size() >= 50);
  REQUIRE(breaks[1].size() == breaks[0].size());
  for (std::size_t k = 0; k < breaks[0].size(); ++k) {
    CHECK(breaks[1][k].first == breaks[0][k].first);
    CHECK(std::abs(breaks[1][k].second - breaks[0][k].second) < 1e-12);
  }
  REQUIRE(centres[1].size() == centres[0].size());
  double worst = 0;
  for (std::size_t i = 0; i < centres[0].size(); ++i)
    for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(centres[0][i][c] - centres[1][i][c]));
  INFO("largest difference of a centre " << worst << " m, sorts " << sorts[1]);
  CHECK(worst < 1e-12);
}
