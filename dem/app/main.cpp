// needle-dem: DEM of breakable spherocylinders (thin CLI over needle_dem).
#include <CLI/CLI.hpp>
#include <omp.h>

#include <iostream>

#include "common/app/CommandLine.hpp"
#include "common/app/GuardedMain.hpp"
#include "common/io/AtomicOutput.hpp"
#include "common/log/Log.hpp"
#include "dem/scene/RunEstimate.hpp"
#include "dem/effects/EffectRegistry.hpp"
#include "dem/run/Runner.hpp"
#include "dem/sim/Simulation.hpp"
#include "dem/sim/WorkClock.hpp"

using namespace needle;
using namespace needle::dem;

namespace {
// Every file a scene makes the run read.
std::vector<FilePlan::Entry> sceneInputs(const Scene& scene, const std::string& scene_file) {
  std::vector<FilePlan::Entry> in{{scene_file, "the scene"}};
  for (const auto& w : scene.walls)
    if (!w.stl.empty()) in.push_back({w.stl, "the STL mesh of wall \"" + w.name + "\""});
  for (const auto& g : scene.groups)
    if (!g.csv.empty()) in.push_back({g.csv, "a particle CSV"});
  return in;
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"needle-dem: discrete element simulation of breakable spherocylinders (needle-shaped crystals).\n"
               "Hertz-Mindlin contacts (paper Eqs. 1-2, as LIGGGHTS hertz/tangential history), plane, cylinder and\n"
               "STL mesh walls, phases with end conditions; outputs dem.h5, VTP frames (OVITO/ParaView) and checkpoints.\n"
               "SI units throughout; impeller speeds in the scene as rpm or rad/s.",
               "needle-dem"};
  app.require_subcommand(1);
  std::string scene_file, out, restart;
  int threads = 0, verbose = 0;
  bool quiet = false, no_frames = false, overwrite = false;
  auto* run = app.add_subcommand("run", "run a scene through its phases");
  run->add_option("scene", scene_file, "scene JSON")->required();
  run->add_option("-o,--out", out, "output folder (default: the scene's output.folder)");
  run->add_option("--restart", restart, "continue from this checkpoint of the same scene");
  run->add_option("-t,--threads", threads, "OpenMP threads (default: OMP_NUM_THREADS or all cores)")
      ->check(CLI::Range(1, 4096));
  run->add_flag("--no-frames", no_frames, "write no VTP frames");
  run->add_flag("--overwrite", overwrite,
                "the output folder may hold another run: remove that run's outputs first (otherwise exit 2)");
  auto* validate = app.add_subcommand("validate", "check a scene (and build it: insertion, meshes) without running");
  validate->add_option("scene", scene_file, "scene JSON")->required();
  for (auto* c : {run, validate}) {
    c->add_flag("-v,--verbose", verbose, "more detail");
    c->add_flag("-q,--quiet", quiet, "warnings and errors only");
  }
  if (auto rc = parseCommandLine(app, argc, argv)) return *rc;
  setupLogging("needle-dem", quiet ? -1 : verbose);
  removePartialOutputsOnSignal();
  if (threads > 0) omp_set_num_threads(threads);
  return guardedMain([&] {
    const Scene scene = Scene::load(scene_file);
    if (validate->parsed()) {
      const WorkClock work;  // (validation runs no step)
      Simulation sim(scene, sceneEffects(work));  // effects too: each checks its own block
      std::cout << "ok: " << scene_file << " is valid: " << sim.particles().size() << " particles, " << sim.walls().size()
                << " walls, " << scene.phases.size() << " phases, time step " << sim.dt() << " s, about "
                << std::max(1.0, std::round(kBytesPerParticle * sim.particles().size() / (1024.0 * 1024.0)))
                << " MiB to start (this machine has "
                << std::round(availableMemoryBytes() / (1024.0 * 1024.0 * 1024.0)) << " GiB)\n";
      return 0;
    }
    Provenance prov("needle-dem", argc, argv);
    prov.addJsonInput("scene", scene_file, scene.json);
    prov.setSeed(scene.seed);
    RunOptions o;
    o.out = out;
    if (!restart.empty()) o.restart = restart;
    o.frames = !no_frames;
    o.replace = overwrite;
    o.inputs = sceneInputs(scene, scene_file);
    if (o.restart) o.inputs.push_back({*o.restart, "the checkpoint, --restart"});
    const RunSummary s = runScene(scene, o, prov);
    if (s.interrupted) return 143;  // 128 + SIGTERM: stopped, resumable
    spdlog::info("wrote {}", s.dem_h5.string());
    return 0;
  });
}
