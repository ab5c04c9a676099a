// See DaughterFit.hpp.
#include "coupling/fit/DaughterFit.hpp"

#include <gsl/gsl_blas.h>
#include <gsl/gsl_cdf.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <gsl/gsl_multimin.h>
#include <gsl/gsl_randist.h>

#include <Eigen/Dense>
#include <cmath>

#include "common/errors/InputError.hpp"

namespace needle::coupling {

namespace {

struct Sample {
  const std::vector<double>* y;
  std::vector<double> lo, hi;
};

// Negative log-likelihood of the truncated normal and its gradient in (μ, ln s).
double truncatedNll(const Sample& S, double mu, double ls, double* grad) {
  const double s = std::exp(ls);
  double f = 0, gmu = 0, gls = 0;
  for (std::size_t i = 0; i < S.y->size(); ++i) {
    const double z = ((*S.y)[i] - mu) / s, a = (S.lo[i] - mu) / s, b = (S.hi[i] - mu) / s;
    const double Z = gsl_cdf_ugaussian_P(b) - gsl_cdf_ugaussian_P(a);
    if (!(Z > 0)) return GSL_POSINF;
    const double pa = gsl_ran_ugaussian_pdf(a), pb = gsl_ran_ugaussian_pdf(b);
    f += ls + 0.5 * z * z + std::log(Z);
    gmu += -z / s + (pa - pb) / (s * Z);
    gls += 1.0 - z * z + (a * pa - b * pb) / Z;
  }
  if (grad) {
    grad[0] = gmu;
    grad[1] = gls;
  }
  return f;
}

double tf(const gsl_vector* v, void* u) { return truncatedNll(*static_cast<Sample*>(u), gsl_vector_get(v, 0), gsl_vector_get(v, 1), nullptr); }
void tdf(const gsl_vector* v, void* u, gsl_vector* g) {
  double gr[2];
  truncatedNll(*static_cast<Sample*>(u), gsl_vector_get(v, 0), gsl_vector_get(v, 1), gr);
  gsl_vector_set(g, 0, gr[0]);
  gsl_vector_set(g, 1, gr[1]);
}
void tfdf(const gsl_vector* v, void* u, double* f, gsl_vector* g) {
  *f = tf(v, u);
  tdf(v, u, g);
}

// Observed information in (μ, ln s): central differences of the analytic gradient, symmetrised.
Eigen::Matrix2d observedInformation(const Sample& S, double mu, double ls) {
  Eigen::Matrix2d H;
  constexpr double h = 1e-5;
  for (int j = 0; j < 2; ++j) {
    double gp[2], gm[2];
    const double dm = j == 0 ? h : 0, dl = j == 1 ? h : 0;
    truncatedNll(S, mu + dm, ls + dl, gp);
    truncatedNll(S, mu - dm, ls - dl, gm);
    for (int i = 0; i < 2; ++i) H(i, j) = (gp[i] - gm[i]) / (2 * h);
  }
  return 0.5 * (H + H.transpose());
}

// BFGS from the sample's moments. It stops once its line search cannot improve in floating
// point, which can leave a gradient above any fixed tolerance; newtonFinish takes it from there.
void bfgs(const Sample& S, double& mu, double& ls, long events) {
  gsl_multimin_function_fdf fn{tf, tdf, tfdf, 2, const_cast<Sample*>(&S)};
  gsl_vector* x = gsl_vector_alloc(2);
  gsl_vector_set(x, 0, mu);
  gsl_vector_set(x, 1, ls);
  gsl_multimin_fdfminimizer* s = gsl_multimin_fdfminimizer_alloc(gsl_multimin_fdfminimizer_vector_bfgs2, 2);
  gsl_error_handler_t* old = gsl_set_error_handler_off();
  gsl_multimin_fdfminimizer_set(s, &fn, x, 0.01, 0.1);
  int status = GSL_CONTINUE;
  for (int it = 0; it < 500 && status == GSL_CONTINUE; ++it) {
    if (gsl_multimin_fdfminimizer_iterate(s)) break;
    status = gsl_multimin_test_gradient(s->gradient, 1e-8 * (1.0 + static_cast<double>(events)));
  }
  mu = gsl_vector_get(s->x, 0);
  ls = gsl_vector_get(s->x, 1);
  gsl_multimin_fdfminimizer_free(s);
  gsl_vector_free(x);
  gsl_set_error_handler(old);
}

// Newton steps on the observed information, each taken only if it lowers the NLL. Returns the
// Newton decrement gᵀ H⁻¹ g at the end: twice the NLL still to gain, so below 1e-10 the estimate
// lies within about 1e-5 standard errors of the optimum (the scale-free test of convergence).
double newtonFinish(const Sample& S, double& mu, double& ls) {
  double decrement = INFINITY;
  for (int it = 0; it < 20; ++it) {
    double g[2];
    const double f = truncatedNll(S, mu, ls, g);
    const Eigen::Matrix2d H = observedInformation(S, mu, ls);
    Eigen::LLT<Eigen::Matrix2d> llt(H);
    if (llt.info() != Eigen::Success || !std::isfinite(f)) return INFINITY;  // not at a minimum
    const Eigen::Vector2d step = llt.solve(Eigen::Vector2d(g[0], g[1]));
    decrement = Eigen::Vector2d(g[0], g[1]).dot(step);
    if (decrement < 1e-10) return decrement;
    double t = 1.0;
    while (t > 1e-4 && !(truncatedNll(S, mu - t * step(0), ls - t * step(1), nullptr) < f)) t *= 0.5;
    if (t <= 1e-4) return decrement;  // no step lowers it in floating point
    mu -= t * step(0);
    ls -= t * step(1);
  }
  return decrement;
}

}  // namespace

GaussianFit fitTruncatedGaussian(const std::vector<double>& y, const std::vector<double>& parent_ar, double min_fragment_ar,
                                 long min_events, bool allow_sparse) {
  GaussianFit out;
  out.events = static_cast<long>(y.size());
  if (out.events < min_events) {
    if (!allow_sparse)
      throw InputError("daughter fit: only " + std::to_string(out.events) + " breakage events (need " +
                       std::to_string(min_events) + "; pass --allow-sparse to write a flagged fit)");
    out.flags.push_back("only " + std::to_string(out.events) + " events");
  }
  if (out.events < 2) throw InputError("daughter fit: needs at least 2 events, has " + std::to_string(out.events));
  Sample S{&y, {}, {}};
  double m1 = 0, m2 = 0;
  for (std::size_t i = 0; i < y.size(); ++i) {
    const double lo = std::min(0.5, min_fragment_ar / parent_ar[i]);
    S.lo.push_back(lo);
    S.hi.push_back(1.0 - lo);
    m1 += y[i];
    m2 += y[i] * y[i];
  }
  double mu = m1 / y.size(), ls = 0.5 * std::log(std::max(m2 / y.size() - mu * mu, 1e-6));
  bfgs(S, mu, ls, out.events);
  const double decrement = newtonFinish(S, mu, ls);
  out.converged = decrement < 1e-10;
  out.log_likelihood = -truncatedNll(S, mu, ls, nullptr);
  if (!out.converged)
    out.flags.push_back("the minimiser did not converge (Newton decrement " + std::to_string(decrement) + ")");
  const Eigen::Matrix2d H = observedInformation(S, mu, ls);
  out.mean = mu;
  out.sd = std::exp(ls);
  if (!(std::abs(H.determinant()) > 0) || !H.allFinite()) {
    out.flags.push_back("singular information matrix");
    out.identifiable = false;
  } else {
    const Eigen::Matrix2d C = H.inverse();
    out.mean_se = std::sqrt(C(0, 0));
    out.sd_se = out.sd * std::sqrt(C(1, 1));
    out.cov = out.sd * C(0, 1);
  }
  return out;
}

FractionHistogram fractionHistogram(const std::vector<double>& y, std::size_t bins) {
  FractionHistogram h;
  for (std::size_t k = 0; k <= bins; ++k) h.edges.push_back(static_cast<double>(k) / bins);
  h.counts.assign(bins, 0.0);
  for (double v : y)
    for (double f : {v, 1.0 - v}) h.counts[std::min(bins - 1, static_cast<std::size_t>(f * bins))] += 1;
  return h;
}

namespace {
struct HistData {
  const FractionHistogram* h;
  double total;
};

int histResiduals(const gsl_vector* p, void* u, gsl_vector* r) {
  const auto* d = static_cast<HistData*>(u);
  const double mu = gsl_vector_get(p, 0), s = gsl_vector_get(p, 1);
  for (std::size_t k = 0; k < d->h->counts.size(); ++k) {
    const double lo = d->h->edges[k], hi = d->h->edges[k + 1];
    const double model = d->total * (gsl_cdf_gaussian_P(hi - mu, s) - gsl_cdf_gaussian_P(lo - mu, s));  // the bin's share
    gsl_vector_set(r, k, (model - d->h->counts[k]) / std::sqrt(std::max(1.0, d->h->counts[k])));
  }
  return GSL_SUCCESS;
}
}  // namespace

GaussianFit fitGaussianToHistogram(const FractionHistogram& h) {
  GaussianFit out;
  double total = 0, m1 = 0, m2 = 0;
  for (std::size_t k = 0; k < h.counts.size(); ++k) {
    const double c = 0.5 * (h.edges[k] + h.edges[k + 1]);
    total += h.counts[k];
    m1 += h.counts[k] * c;
    m2 += h.counts[k] * c * c;
  }
  out.events = static_cast<long>(total / 2);
  if (total < 4) throw InputError("daughter histogram fit: fewer than 2 events");
  const double mean0 = m1 / total, sd0 = std::sqrt(std::max(m2 / total - mean0 * mean0, 1e-6));
  HistData d{&h, total};
  gsl_multifit_nlinear_fdf fdf{};
  fdf.f = histResiduals;
  fdf.df = nullptr;  // GSL's finite-difference Jacobian
  fdf.n = h.counts.size();
  fdf.p = 2;
  fdf.params = &d;
  auto params = gsl_multifit_nlinear_default_parameters();
  gsl_multifit_nlinear_workspace* w = gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &params, fdf.n, 2);
  gsl_vector* x = gsl_vector_alloc(2);
  gsl_vector_set(x, 0, mean0);
  gsl_vector_set(x, 1, sd0);
  gsl_error_handler_t* old = gsl_set_error_handler_off();
  gsl_multifit_nlinear_init(x, &fdf, w);
  int info = 0;
  const int status = gsl_multifit_nlinear_driver(200, 1e-10, 1e-10, 1e-12, nullptr, nullptr, &info, w);
  out.converged = status == GSL_SUCCESS;
  gsl_matrix* cov = gsl_matrix_alloc(2, 2);
  gsl_multifit_nlinear_covar(gsl_multifit_nlinear_jac(w), 0.0, cov);
  const gsl_vector* r = gsl_multifit_nlinear_residual(w);
  gsl_blas_ddot(r, r, &out.chi2);
  out.dof = static_cast<long>(fdf.n) - 2;
  out.mean = gsl_vector_get(gsl_multifit_nlinear_position(w), 0);
  out.sd = std::abs(gsl_vector_get(gsl_multifit_nlinear_position(w), 1));
  out.mean_se = std::sqrt(gsl_matrix_get(cov, 0, 0));
  out.sd_se = std::sqrt(gsl_matrix_get(cov, 1, 1));
  out.cov = gsl_matrix_get(cov, 0, 1);
  gsl_set_error_handler(old);
  gsl_matrix_free(cov);
  gsl_vector_free(x);
  gsl_multifit_nlinear_free(w);
  if (!out.converged) out.flags.push_back("least squares did not converge");
  return out;
}

}  // namespace needle::coupling
