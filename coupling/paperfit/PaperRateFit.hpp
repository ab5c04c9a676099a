// The paper's own rate extraction (section 5.5, Eq. 12, Fig. 18): S_i per (interval, class) from
// the histogram counts, classes AR 6-10, the exp(-c AR) collapse and a power-law fit of the
// collapsed curves, by least squares. It stands beside RateFit (Poisson likelihood with exact
// exposures) so that a difference from the paper's kernels can be told apart from a difference
// of method. Eq. 12 leaves open what ΔN_i counts; each reading below is one answer.
#pragma once
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "coupling/demfile/DemBreakageLog.hpp"
#include "coupling/occupancy/ClassOccupancy.hpp"

namespace needle::coupling {

// What ΔN_i and N_i of Eq. 12, S_i = ΔN_i / (N_i ω Δt σ_lid/σ_Y) = ΔN_i / (N_i ΔW), are taken to be.
enum class PaperReading {
  interval,    // ΔN_i: breaks of class-i parents in the interval; N_i: the class at its start
  net,         // ΔN_i: N_i(start) - N_i(end), the class's net loss (daughters born into it count against it)
  cumulative,  // ΔN_i: breaks of class-i parents since breakage began; N_i: the class at the interval's end
};

PaperReading parsePaperReading(const std::string& name);  // InputError for another name
std::string paperReadingName(PaperReading r);

struct PaperFitOptions {
  PaperReading reading = PaperReading::interval;
  std::vector<double> class_edges;  // a subset of the histogram's edges; empty: the histogram's
  double min_ar = 6, max_ar = 10;  // parent classes whose centre lies in [min_ar, max_ar] (Fig. 18)
  std::size_t outputs_per_interval = 1;
  double work_min = 0, work_max = std::numeric_limits<double>::infinity();
  std::optional<double> fixed_c;   // collapse with this c instead of fitting it
};

struct PaperCell {
  double W, ar, S;   // W where the reading places the value, the class centre, Eq. 12
  double dN, N;      // its numerator and the class count it divides by
};

struct PaperRateFit {
  PaperReading reading = PaperReading::interval;
  std::vector<PaperCell> cells;  // every (interval, class) with N_i > 0
  std::size_t positive_cells = 0;  // S > 0: those a logarithm can take
  // Step 1, the collapse: ln S = ln A + p ln W + c AR by ordinary least squares over the cells
  // with S > 0 (cells with no break cannot enter; that drops the low counts).
  double log_A = 0, log_p = 0, c = 0, log_A_se = 0, log_p_se = 0, c_se = 0;
  bool c_fixed = false;
  // Step 2, the power fit (Fig. 18b): S e^{-c AR} = A W^p by nonlinear least squares (GSL,
  // unweighted, every cell), c from step 1. Errors from the residual scatter.
  double A = 0, p = 0, A_se = 0, p_se = 0, rms = 0;
  bool converged = false;  // false too where the optimum is no power law: A < 0, a vanishing curve, no SE (flags)
  std::vector<std::string> flags;
};

// Throws InputError (naming the file) when fewer than four cells hold a positive S.
PaperRateFit fitPaperEq12(const DemBreakageLog& log, const PaperFitOptions& options);

}  // namespace needle::coupling
