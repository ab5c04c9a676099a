// What needle-extract reads from a dem.h5 (DESIGN.md, "Minimum names"): the breakage events
// and the aspect-ratio histograms at the output times, checked as they are read.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

namespace needle::coupling {

struct BreakageEvent {
  double time, work;              // s, W as recorded
  double parent_length, parent_ar;  // m, L/D
  double daughter_length_1, daughter_length_2;  // m
  double cut_fraction;            // daughter 1 / parent length
  long long parent_id;
  // L/D of the daughters as the DEM classified them (/events/daughter_ar_*; when a file lacks
  // them, parent_ar × length / parent length, which may round differently at a class edge).
  double daughter_ar_1, daughter_ar_2;
};

struct DemBreakageLog {
  std::filesystem::path path;
  std::string file_sha256, scene_sha256, provenance_json;
  std::vector<BreakageEvent> events;  // sorted by work
  std::vector<double> hist_time, hist_work, edges;  // T, T, C + 1
  std::vector<double> counts;                       // T x C, row-major
  double enabled_work = 0;                          // W at which breakage became possible

  std::size_t classes() const { return edges.size() - 1; }
  std::size_t outputs() const { return hist_time.size(); }
  double count(std::size_t output, std::size_t cls) const { return counts[output * classes() + cls]; }

  // Throws InputError naming the file, the dataset and, for bad events, the row.
  static DemBreakageLog read(const std::filesystem::path& path);
};

}  // namespace needle::coupling
