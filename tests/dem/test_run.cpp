// Running a scene: only the named effects are built, VTP frames OVITO reads, and bad scenes
// refused clearly by needle-dem with nothing written.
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

TEST_CASE("only the effects a scene names are built", "[dem][effects]") {
  Props m;
  Simulation bare(makeScene(sceneJson(m, 1e-3, 1.0, 2, nlohmann::json::array())), namedEffects());
  CHECK(bare.builtEffects().empty());
  CHECK(bare.walls().empty());
  CHECK_FALSE(bare.kernel().friction);
  // No gravity named: a particle at rest stays at rest.
  for (int s = 0; s < 100; ++s) bare.advance();
  CHECK(bare.particles().vz[0] == 0.0);
  CHECK(bare.timings().body == Approx(0.0).margin(1e-3));
  Simulation full(makeScene(sceneJson(m, 1e-3, 1.0, 2, {"gravity", "friction", "contact_damping"}, {plane("floor", {0, 0, 0}, {0, 0, 1})})), namedEffects());
  const auto e = full.builtEffects();
  CHECK(e == std::vector<std::string>{"gravity", "friction", "contact_damping", "wall:floor"});
}

TEST_CASE("VTP frames carry the OVITO spherocylinder arrays as inline base64", "[dem][output]") {
  Props m;
  Simulation sim(makeScene(sceneJson(m, 1e-3, 10.0, 3, nlohmann::json::array())), namedEffects());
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

TEST_CASE("needle-dem warns when breakage begins before the lid carries its load", "[dem][cli]") {
  // A box of rods settles under a lid hung above it; breakage switched on at once warns (the lid
  // carries nothing, yet W would count sigma_lid), switched on after a compression that ends
  // when the lid carries its load does not.
  const fs::path dir = fs::temp_directory_path() / "needle-dem-lid";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const double force = 0.05;  // N, about ten times the bed's weight
  auto run = [&](const std::string& name, bool compress) {
    nlohmann::json s = boxScene(40, 4.0, 0, 0.02);
    s["materials"][0]["tensile_strength"] = 1e9;
    s["effects"].push_back("breakage");
    nlohmann::json lid = plane("lid", {0, 0, 0.03}, {0, 0, -1});
    lid["role"] = "lid";
    s["walls"].push_back(lid);
    const nlohmann::json servo = {{"lid", {{"servo", {{"force", force}, {"max_speed", 0.5}}}}}};
    s["phases"] = {{{"name", "settle"}, {"steps", 3000}}};
    if (compress)
      s["phases"].push_back({{"name", "compress"}, {"walls", servo}, {"until", {{"lid_force_reaches", 0.95 * force}, {"max_time", 1.0}}}, {"check_every", 10}});
    s["phases"].push_back({{"name", "break"}, {"walls", servo}, {"steps", 10}, {"breakage", true}});
    s["output"] = {{"folder", (dir / name).string()}};
    std::ofstream(dir / (name + ".json")) << s.dump();
    return needle::test::runCommand(std::string(NEEDLE_DEM_EXE) + " run -t 1 --no-frames " + (dir / (name + ".json")).string());
  };
  const auto hung = run("hung", false);
  INFO(hung.output);
  CHECK(hung.status == 0);
  CHECK_THAT(hung.output, Catch::Contains("phase \"break\" turns breakage on while the lid carries 0 % of its servo load"));
  const auto loaded = run("loaded", true);
  INFO(loaded.output);
  CHECK(loaded.status == 0);
  CHECK_THAT(loaded.output, Catch::Contains("phase \"compress\" ended"));
  CHECK_THAT(loaded.output, !Catch::Contains("turns breakage on"));
  CHECK_THAT(loaded.output, !Catch::Contains("max_time"));
}
