// See PaperRateFit.hpp.
#include "coupling/paperfit/PaperRateFit.hpp"

#include <gsl/gsl_blas.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_multifit.h>
#include <gsl/gsl_multifit_nlinear.h>

#include <algorithm>
#include <cmath>

#include "common/errors/InputError.hpp"

namespace needle::coupling {

PaperReading parsePaperReading(const std::string& name) {
  if (name == "interval") return PaperReading::interval;
  if (name == "net") return PaperReading::net;
  if (name == "cumulative") return PaperReading::cumulative;
  throw InputError("--paper-reading: '" + name + "' is not one of interval, net, cumulative");
}

std::string paperReadingName(PaperReading r) {
  switch (r) {
    case PaperReading::interval: return "interval";
    case PaperReading::net: return "net";
    case PaperReading::cumulative: return "cumulative";
  }
  return "?";
}

namespace {

// Breaks per analysis class of the parent in (W_from, W_to], W as recorded.
std::vector<double> breaksBetween(const DemBreakageLog& log, const ClassGrid& grid, double W_from, double W_to) {
  std::vector<double> k(grid.size(), 0.0);
  for (const BreakageEvent& e : log.events) {
    if (!(e.work > W_from) || e.work > W_to) continue;
    const std::size_t c = grid.locate(e.parent_ar);
    if (c != ClassGrid::npos) k[c] += 1;
  }
  return k;
}

std::vector<double> countsAt(const DemBreakageLog& log, const ClassGrid& grid, std::size_t row) {
  std::vector<double> n(grid.size(), 0.0);
  for (std::size_t h = 0; h < log.classes(); ++h)
    if (grid.from_histogram[h] != ClassGrid::npos) n[grid.from_histogram[h]] += log.count(row, h);
  return n;
}

// Eq. 12 under the chosen reading, for every interval and selected class with N_i > 0.
std::vector<PaperCell> eq12Cells(const DemBreakageLog& log, const PaperFitOptions& o) {
  const ClassGrid grid = analysisGrid(log, o.class_edges);
  std::vector<std::size_t> classes;
  for (std::size_t c = 0; c < grid.size(); ++c)
    if (grid.pivots[c] >= o.min_ar - 1e-9 && grid.pivots[c] <= o.max_ar + 1e-9) classes.push_back(c);
  if (classes.empty())
    throw InputError(log.path.string() + ": /histograms/edges: no class centre lies in the paper method's range [" +
                     std::to_string(o.min_ar) + ", " + std::to_string(o.max_ar) + "] (--paper-classes)");
  const double origin = log.enabled_work;
  const bool cumulative = o.reading == PaperReading::cumulative;
  std::vector<PaperCell> cells;
  for (std::size_t k0 = 0; k0 + o.outputs_per_interval < log.outputs(); k0 += o.outputs_per_interval) {
    const std::size_t k1 = k0 + o.outputs_per_interval;
    const double Wa = log.hist_work[k0] - origin, Wb = log.hist_work[k1] - origin, dW = Wb - Wa;
    if (!(dW > 0) || Wa < o.work_min - 1e-12 || Wb > o.work_max + 1e-12) continue;
    const std::vector<double> breaks = breaksBetween(log, grid, cumulative ? origin : log.hist_work[k0], log.hist_work[k1]);
    const std::vector<double> start = countsAt(log, grid, k0), end = countsAt(log, grid, k1);
    for (std::size_t c : classes) {
      PaperCell cell{0.5 * (Wa + Wb), grid.pivots[c], 0, breaks[c], start[c]};
      if (o.reading == PaperReading::net) cell.dN = start[c] - end[c];
      if (cumulative) {
        cell.W = Wb;
        cell.N = end[c];
      }
      if (!(cell.N > 0)) continue;
      cell.S = cell.dN / (cell.N * dW);
      cells.push_back(cell);
    }
  }
  return cells;
}

// Step 1: ln S = ln A + p ln W + c AR (c moved to the left side when fixed), OLS; GSL scales
// the covariance by the residual variance.
void collapse(PaperRateFit& f, const std::optional<double>& fixed_c) {
  std::vector<const PaperCell*> use;
  for (const PaperCell& c : f.cells)
    if (c.S > 0 && c.W > 0) use.push_back(&c);
  f.positive_cells = use.size();
  const std::size_t n = use.size(), k = fixed_c ? 2 : 3;
  gsl_matrix* X = gsl_matrix_alloc(n, k);
  gsl_vector* y = gsl_vector_alloc(n);
  gsl_vector* b = gsl_vector_alloc(k);
  gsl_matrix* cov = gsl_matrix_alloc(k, k);
  for (std::size_t i = 0; i < n; ++i) {
    gsl_matrix_set(X, i, 0, 1.0);
    gsl_matrix_set(X, i, 1, std::log(use[i]->W));
    if (!fixed_c) gsl_matrix_set(X, i, 2, use[i]->ar);
    gsl_vector_set(y, i, std::log(use[i]->S) - (fixed_c ? *fixed_c * use[i]->ar : 0.0));
  }
  double chisq = 0;
  gsl_multifit_linear_workspace* w = gsl_multifit_linear_alloc(n, k);
  gsl_multifit_linear(X, y, b, cov, &chisq, w);
  f.log_A = gsl_vector_get(b, 0);
  f.log_p = gsl_vector_get(b, 1);
  f.log_A_se = std::sqrt(gsl_matrix_get(cov, 0, 0));
  f.log_p_se = std::sqrt(gsl_matrix_get(cov, 1, 1));
  f.c_fixed = fixed_c.has_value();
  f.c = fixed_c ? *fixed_c : gsl_vector_get(b, 2);
  f.c_se = fixed_c ? 0.0 : std::sqrt(gsl_matrix_get(cov, 2, 2));
  gsl_multifit_linear_free(w);
  gsl_matrix_free(cov);
  gsl_vector_free(b);
  gsl_vector_free(y);
  gsl_matrix_free(X);
}

struct PowerData {
  const PaperRateFit* f;
};

// Residual A W^p − S e^{−c AR} of every cell, and its Jacobian in (A, p).
int powerResiduals(const gsl_vector* x, void* u, gsl_vector* r) {
  const PaperRateFit& f = *static_cast<PowerData*>(u)->f;
  const double A = gsl_vector_get(x, 0), p = gsl_vector_get(x, 1);
  for (std::size_t i = 0; i < f.cells.size(); ++i) {
    const PaperCell& c = f.cells[i];
    gsl_vector_set(r, i, A * std::pow(c.W, p) - c.S * std::exp(-f.c * c.ar));
  }
  return GSL_SUCCESS;
}

int powerJacobian(const gsl_vector* x, void* u, gsl_matrix* J) {
  const PaperRateFit& f = *static_cast<PowerData*>(u)->f;
  const double A = gsl_vector_get(x, 0), p = gsl_vector_get(x, 1);
  for (std::size_t i = 0; i < f.cells.size(); ++i) {
    const double Wp = std::pow(f.cells[i].W, p);
    gsl_matrix_set(J, i, 0, Wp);
    gsl_matrix_set(J, i, 1, A * Wp * std::log(f.cells[i].W));
  }
  return GSL_SUCCESS;
}

// A least-squares optimum where A W^p is below a thousandth of the largest collapsed value at every
// cell (a huge p where every W < 1): values scattered about zero are best fitted by the zero
// curve, which the power law approaches without reaching; its Jacobian is then singular.
bool powerCurveVanishes(const PaperRateFit& f) {
  double curve = 0, data = 0;
  for (const PaperCell& c : f.cells) {
    curve = std::max(curve, std::abs(f.A * std::pow(c.W, f.p)));
    data = std::max(data, std::abs(c.S * std::exp(-f.c * c.ar)));
  }
  return !(curve > 1e-3 * data);
}

// Step 2: the power curve through the collapsed cells, started from step 1.
void powerFit(PaperRateFit& f) {
  PowerData d{&f};
  gsl_multifit_nlinear_fdf fdf{};
  fdf.f = powerResiduals;
  fdf.df = powerJacobian;
  fdf.n = f.cells.size();
  fdf.p = 2;
  fdf.params = &d;
  auto params = gsl_multifit_nlinear_default_parameters();
  gsl_multifit_nlinear_workspace* w = gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &params, fdf.n, 2);
  gsl_vector* x = gsl_vector_alloc(2);
  gsl_vector_set(x, 0, std::exp(f.log_A));
  gsl_vector_set(x, 1, f.log_p);
  gsl_error_handler_t* old = gsl_set_error_handler_off();
  int info = 0;
  int status = gsl_multifit_nlinear_init(x, &fdf, w);
  if (status == GSL_SUCCESS) status = gsl_multifit_nlinear_driver(500, 1e-10, 1e-10, 1e-12, nullptr, nullptr, &info, w);
  f.converged = status == GSL_SUCCESS;
  gsl_matrix* cov = gsl_matrix_alloc(2, 2);
  gsl_multifit_nlinear_covar(gsl_multifit_nlinear_jac(w), 0.0, cov);
  double chisq = 0;
  gsl_blas_ddot(gsl_multifit_nlinear_residual(w), gsl_multifit_nlinear_residual(w), &chisq);
  const double s2 = fdf.n > 2 ? chisq / static_cast<double>(fdf.n - 2) : NAN;
  f.A = gsl_vector_get(gsl_multifit_nlinear_position(w), 0);
  f.p = gsl_vector_get(gsl_multifit_nlinear_position(w), 1);
  f.A_se = std::sqrt(s2 * gsl_matrix_get(cov, 0, 0));
  f.p_se = std::sqrt(s2 * gsl_matrix_get(cov, 1, 1));
  f.rms = std::sqrt(chisq / static_cast<double>(fdf.n));
  gsl_set_error_handler(old);
  gsl_matrix_free(cov);
  gsl_vector_free(x);
  gsl_multifit_nlinear_free(w);
  if (!f.converged) f.flags.push_back("the power-law least squares did not converge");
  if (f.A < 0) {  // a class gaining particles on balance (net reading): a curve, not a breakage rate
    f.converged = false;
    f.flags.push_back("the power-law fit gives A = " + std::to_string(f.A) + " < 0, which is no breakage rate");
  } else if (powerCurveVanishes(f)) {
    f.converged = false;
    f.flags.push_back("the power-law fit degenerates: A W^p vanishes over the cells' W (p = " + std::to_string(f.p) +
                      "), so no power law fits the collapsed values (they scatter about zero, as the net reading's can)");
  } else if (!(std::isfinite(f.p_se) && f.p_se > 0)) {
    f.converged = false;
    f.flags.push_back("the power-law fit has no finite standard error for p (a singular Jacobian at the optimum)");
  }
}

}  // namespace

PaperRateFit fitPaperEq12(const DemBreakageLog& log, const PaperFitOptions& o) {
  if (o.outputs_per_interval < 1) throw InputError("the interval must span at least one output");
  PaperRateFit f;
  f.reading = o.reading;
  f.cells = eq12Cells(log, o);
  const std::size_t positive = static_cast<std::size_t>(
      std::count_if(f.cells.begin(), f.cells.end(), [](const PaperCell& c) { return c.S > 0 && c.W > 0; }));
  if (positive < 4)
    throw InputError(log.path.string() + ": the paper's method (Eq. 12, reading '" + paperReadingName(o.reading) + "') has " +
                     std::to_string(positive) + " cells with S > 0 in classes AR " + std::to_string(o.min_ar) + "-" +
                     std::to_string(o.max_ar) + "; it needs at least 4 (more events, or longer --interval-outputs)");
  collapse(f, o.fixed_c);
  powerFit(f);
  if (f.positive_cells < f.cells.size())
    f.flags.push_back(std::to_string(f.cells.size() - f.positive_cells) + " of " + std::to_string(f.cells.size()) +
                      " cells have S <= 0 and are left out of the collapse (a logarithm cannot take them)");
  return f;
}

}  // namespace needle::coupling
