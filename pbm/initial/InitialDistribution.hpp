// The number of particles per class at t = 0, from a named form: gaussian or lognormal in the
// size variable (integrated over each class), a single class, a table of counts, or a
// histogram read from an HDF5 file (a row of a DEM or PBM output).
#pragma once
#include <string>
#include <optional>
#include <vector>

#include "common/json/JsonInput.hpp"
#include "pbm/grid/SizeGrid.hpp"

namespace needle::pbm {

struct InitialDistribution {
  std::vector<double> N;          // per class
  double outside_grid = 0;        // share of a continuous form that falls outside the grid
  std::string form;
  std::vector<std::string> input_files;  // HDF5 files read (for provenance)
  std::optional<double> work;     // the dimensionless work at the histogram read (work_dataset)
};

// `base` is the folder relative paths in the JSON are taken from (the run file's folder).
InitialDistribution makeInitialDistribution(const JsonInput& j, const SizeGrid& grid, const std::string& base);

}  // namespace needle::pbm
