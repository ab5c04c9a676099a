// Runs a scene through its phases: wall motions per phase, end conditions, the series,
// snapshots, frames and checkpoints at their intervals, a progress line on long runs, a timing
// breakdown at the end, and dem.h5 written atomically when the run completes. SIGTERM,
// SIGINT or SIGHUP writes a checkpoint and stops cleanly; --restart continues the same trajectory.
// The output folder belongs to the run (RunFolder). The state is checked at every series row and
// before every checkpoint (StateCheck): a blown-up run stops with the particle and the quantity,
// leaves the failing state in failed-state.h5 and keeps the last checkpoint, written from a
// checked state.
#pragma once
#include <filesystem>
#include <optional>

#include "common/io/FilePlan.hpp"
#include "common/provenance/Provenance.hpp"
#include "dem/scene/Scene.hpp"

namespace needle::dem {

class Simulation;

struct RunOptions {
  std::filesystem::path out;                     // output folder (default: the scene's)
  std::optional<std::filesystem::path> restart;  // a checkpoint of this scene
  std::optional<long> stop_after_steps;          // stop as SIGTERM would after this many steps (tests)
  bool frames = true;
  bool replace = false;                          // remove another run found in the output folder first
  std::vector<FilePlan::Entry> inputs;           // every file the run reads (the scene, meshes, ...)
};

struct RunSummary {
  long steps = 0;
  double time = 0;
  bool interrupted = false;
  std::filesystem::path dem_h5, checkpoint;
};

RunSummary runScene(const Scene& scene, const RunOptions& options, const Provenance& provenance);

}  // namespace needle::dem
