// What the pair kernel does for breakage: contact sums by plane segment equal to the recorded
// contacts', and the birth overlaps of daughters (visited while held, ended as the rods part).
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

TEST_CASE("the pair kernel's contact sums by plane segment equal the sums over the recorded contacts", "[dem][threads][breakage]") {
  // What breakage's first stress bound reads per particle (the pair resultants, and the pair
  // and wall contacts summed by the segments of its planes), against the contact records
  // summed here, on one thread and on two.
  for (int t = 1; t <= 2; ++t) {
    omp_set_num_threads(t);
    nlohmann::json j = boxScene(1200, 6.0, 1, 0.08);  // above the parallel threshold
    j["effects"].push_back("breakage");
    j["materials"][0]["tensile_strength"] = 1e30;
    Simulation sim(makeScene(j), namedEffects());
    // Random velocities of a few m/s: the rods collide with each other and the walls at once.
    std::mt19937_64 rng(3);
    std::normal_distribution<double> g(0.0, 3.0);
    Particles& q = sim.particles();
    for (std::size_t i = 0; i < q.size(); ++i) q.vx[i] = g(rng), q.vy[i] = g(rng), q.vz[i] = g(rng);
    breakageOf(sim).setOn(sim, true);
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
        if (!(nl.history().touching[k] & (1 << slot))) continue;
        ++slots;
        const double* r = nl.history().record(k, slot);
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
  Simulation skipping(makeScene(j), namedEffects()), visiting(makeScene(j), namedEffects());
  breakageOf(skipping).setOn(skipping, true);
  breakageOf(visiting).setOn(visiting, true);
  int held = 0, free = 0, partly = 0;  // partly: steps with some blocks of pairs flagged, not all
  for (int s = 0; s < 900; ++s) {
    visiting.neighbors().history().setOffsetsHeld(true);
    skipping.advance();
    visiting.advance();
    const NeighborList& nl = skipping.neighbors();
    std::size_t unflagged = 0, flagged_blocks = 0, blocks = (nl.pairs() + ContactHistory::kOffsetBlock - 1) / ContactHistory::kOffsetBlock;
    for (std::size_t k = 0; k < nl.pairs(); ++k) {
      const double* off = &nl.history().offset[3 * k];
      if ((off[0] != 0 || off[1] != 0 || off[2] != 0) && !nl.history().offsetsHeldIn(k / ContactHistory::kOffsetBlock)) ++unflagged;
    }
    for (std::size_t b = 0; b < blocks; ++b) flagged_blocks += nl.history().offsetsHeldIn(b);
    INFO("step " << s);
    REQUIRE(unflagged == 0);
    (nl.history().offsetsHeld() ? held : free) += 1;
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
  Simulation sim(makeScene(j), namedEffects());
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
    if (cs.weight[slot] > 0 && cs.delta[slot] > 0) nl.history().offset[slot] = cs.delta[slot];
  REQUIRE(std::any_of(nl.history().offset.begin(), nl.history().offset.end(), [](double d) { return d > 0; }));
  nl.history().setOffsetsHeld(true);
  sim.computeForces();
  for (int s = 0; s < 3000; ++s) sim.advance();
  const double gap = std::abs(p.x[1] - p.x[0]) - p.half[0] - p.half[1] - 2 * R;
  INFO("gap between the caps " << gap << " m");
  REQUIRE(gap > 0.1 * R);
  REQUIRE(nl.pairs() == 1);  // still listed: the overlaps below are the pair's
  CHECK(std::all_of(nl.history().offset.begin(), nl.history().offset.end(), [](double d) { return d == 0; }));
  CHECK_FALSE(nl.history().offsetsHeld());
}
