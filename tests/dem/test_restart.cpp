// Checkpoint and restart: a run stopped (as SIGTERM would) and resumed continues the same
// trajectory, with an adaptive skin, a pressing lid and breakage on.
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
  // The particles are also renumbered in space every 500 steps (neighbor.sort_every): the
  // resumed run must do so at the same steps, and its last snapshot list them alike.
  nlohmann::json j = boxScene(400, 6.0, 14000, 0.03);
  j["output"] = {{"series_every", 100}, {"snapshot_every", 14000}};
  j["neighbor"] = {{"sort_every", 500}};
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
  CHECK(ra.numberAttribute("/timings", "particle_sorts") >= 10);
  CHECK(ra.integers("/snapshots/snapshot_000014000/id") == rc.integers("/snapshots/snapshot_000014000/id"));
  CHECK(ra.doubles("/snapshots/snapshot_000014000/position") == rc.doubles("/snapshots/snapshot_000014000/position"));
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
