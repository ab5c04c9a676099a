// The distribution of the particles' largest internal stress (paper Fig. 11, and the mean
// particle stress of Fig. 18b): every `every` steps while breakage is on, each breakable
// particle's largest tensile stress σ over its planes (Eq. 3), over a reference stress, counted
// into a histogram. Recorded only when the scene asks (breakage.stress_every).
#pragma once
#include <nlohmann/json.hpp>

#include <span>
#include <vector>

#include "common/hdf5/H5File.hpp"
#include "dem/checkpoint/Archive.hpp"
#include "dem/output/ColumnTable.hpp"

namespace needle::dem {

struct StressRecordOptions {
  long every = 0;               // steps; 0: not recorded
  double reference = 0;         // Pa; 0: each particle's tensile strength (the paper's σ_Y)
  std::vector<double> edges;    // of σ/reference, increasing
};

class StressRecord {
 public:
  explicit StressRecord(StressRecordOptions o);
  bool due(long step) const { return step % o_.every == 0; }
  double reference() const { return o_.reference; }
  // One row: the ratios σ/reference of every particle recorded at this step.
  void add(double time, double work, std::span<const double> ratios);
  void write(const h5::Group& g) const;
  void save(ArchiveWriter& a) const;
  void load(ArchiveReader& a);

 private:
  StressRecordOptions o_;
  ColumnTable rows_{std::vector<Column>{{"time", "s", ""},
                                        {"work", "1", "dimensionless work W"},
                                        {"mean_ratio", "1", "number mean of sigma/reference over the particles"},
                                        {"max_ratio", "1", "the largest sigma/reference"},
                                        {"n_particles", "1", "particles recorded (breakable, with planes)", true},
                                        {"above_last_edge", "1", "particles at or above the last edge", true}}};
  std::vector<double> counts_;  // rows x bins
};

}  // namespace needle::dem
