// How many particles each class held, and when, between the histogram outputs of a dem.h5:
// each interval starts from the histogram and is replayed event by event (a break removes the
// parent from its class and adds two daughters), so the exposure ∫N_i dW that the rate
// estimates divide by is exact rather than an average of the two ends.
#pragma once
#include <limits>
#include <vector>

#include "coupling/demfile/DemBreakageLog.hpp"

namespace needle::coupling {

// Analysis classes: edges chosen from the histogram's own edges (so counts merge exactly).
struct ClassGrid {
  std::vector<double> edges, pivots;
  std::vector<std::size_t> from_histogram;  // histogram class -> analysis class (npos: outside)
  std::size_t size() const { return pivots.size(); }
  std::size_t locate(double ar) const;      // npos when outside [edges.front(), edges.back())
  static constexpr std::size_t npos = std::numeric_limits<std::size_t>::max();
};

// `edges` empty: the histogram's. Otherwise each edge must be one of the histogram's edges.
ClassGrid analysisGrid(const DemBreakageLog& log, const std::vector<double>& edges);

struct OccupancyOptions {
  double work_min = 0;                                         // W counted from breakage start
  double work_max = std::numeric_limits<double>::infinity();
  std::size_t outputs_per_interval = 1;
};

struct Occupancy {
  struct Segment {
    double Wa, Wb, ta, tb, n;  // n particles in the class for W in [Wa, Wb], t in [ta, tb]
  };
  ClassGrid grid;
  std::vector<double> W_start, W_end, t_start, t_end;  // per interval (W from breakage start)
  std::vector<double> mean_ar;                         // system number-mean AR at interval start
  std::vector<double> events, exposure_t, exposure_W;  // interval x class
  std::vector<std::vector<Segment>> segments;          // [interval * classes + class]
  std::vector<double> daughters;                       // class x class: daughters in i from parents in j
  std::vector<double> fractions;                       // cut fraction of every event used
  std::vector<double> fraction_parent_ar;              // its parent's AR
  std::size_t events_used = 0, events_outside_grid = 0;
  double max_mismatch = 0;  // largest |replayed − histogram| class count at an interval end

  std::size_t intervals() const { return W_start.size(); }
  std::size_t classes() const { return grid.size(); }
  std::size_t at(std::size_t m, std::size_t c) const { return m * classes() + c; }
  // ∫ N_c W^p dW over interval m (W from breakage start), and its derivative in p.
  double exposureWp(std::size_t m, std::size_t c, double p) const;
  double exposureWpDerivative(std::size_t m, std::size_t c, double p) const;
};

Occupancy reconstructOccupancy(const DemBreakageLog& log, const ClassGrid& grid, const OccupancyOptions& options);

}  // namespace needle::coupling
