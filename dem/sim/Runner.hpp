// Runs a scene through its phases: wall motions per phase, end conditions, the series,
// snapshots, frames and checkpoints at their intervals, a progress line on long runs, a timing
// breakdown at the end, and dem.h5 written atomically when the run completes. SIGTERM or
// SIGINT writes a checkpoint and stops cleanly; --restart continues the same trajectory.
#pragma once
#include <filesystem>
#include <optional>

#include "common/provenance/Provenance.hpp"
#include "dem/scene/Scene.hpp"

namespace needle::dem {

class Simulation;

struct RunOptions {
  std::filesystem::path out;                     // output folder (default: the scene's)
  std::optional<std::filesystem::path> restart;  // a checkpoint of this scene
  std::optional<long> stop_after_steps;          // stop as SIGTERM would after this many steps (tests)
  bool frames = true;
};

struct RunSummary {
  long steps = 0;
  double time = 0;
  bool interrupted = false;
  std::filesystem::path dem_h5, checkpoint;
};

RunSummary runScene(const Scene& scene, const RunOptions& options, const Provenance& provenance);

}  // namespace needle::dem
