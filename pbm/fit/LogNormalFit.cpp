// See LogNormalFit.hpp.
#include "pbm/fit/LogNormalFit.hpp"

#include <gsl/gsl_blas.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <gsl/gsl_vector.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "common/errors/InputError.hpp"

namespace needle::pbm {

double logNormalDensity(double x, double a, double b) {
  if (!(x > 0)) return 0.0;
  const double z = (std::log(x) - a) / b;
  return std::exp(-0.5 * z * z) / (x * b * std::sqrt(2.0 * std::numbers::pi));
}

namespace {
struct Data {
  std::span<const double> x, y;
  std::vector<double> w;  // 1/sigma, or 1
};

int residuals(const gsl_vector* p, void* user, gsl_vector* r) {
  const auto* d = static_cast<Data*>(user);
  const double a = gsl_vector_get(p, 0), b = gsl_vector_get(p, 1);
  for (std::size_t i = 0; i < d->x.size(); ++i)
    gsl_vector_set(r, i, d->w[i] * (logNormalDensity(d->x[i], a, b) - d->y[i]));
  return GSL_SUCCESS;
}

int jacobian(const gsl_vector* p, void* user, gsl_matrix* J) {
  const auto* d = static_cast<Data*>(user);
  const double a = gsl_vector_get(p, 0), b = gsl_vector_get(p, 1);
  for (std::size_t i = 0; i < d->x.size(); ++i) {
    const double f = logNormalDensity(d->x[i], a, b);
    const double u = std::log(d->x[i]) - a;
    gsl_matrix_set(J, i, 0, d->w[i] * f * u / (b * b));
    gsl_matrix_set(J, i, 1, d->w[i] * f * (u * u / (b * b * b) - 1.0 / b));
  }
  return GSL_SUCCESS;
}
}  // namespace

LogNormalFit fitLogNormal(std::span<const double> x, std::span<const double> density, std::span<const double> sigma) {
  const std::size_t n = x.size();
  if (density.size() != n || (!sigma.empty() && sigma.size() != n))
    throw ComputationError("log-normal fit: x, density and sigma must have the same length");
  if (n < 3) throw ComputationError("log-normal fit: needs at least 3 points, got " + std::to_string(n));
  // Start from the log-normal with the data's mean and variance (trapezoid-free: point masses).
  double m0 = 0, m1 = 0, m2 = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(x[i] > 0)) throw ComputationError("log-normal fit: sizes must be > 0");
    if (!std::isfinite(density[i])) throw ComputationError("log-normal fit: density is not finite");
    const double w = i + 1 < n ? x[i + 1] - x[i] : x[i] - x[i - 1];
    m0 += density[i] * w;
    m1 += density[i] * w * x[i];
    m2 += density[i] * w * x[i] * x[i];
  }
  if (!(m0 > 0)) throw ComputationError("log-normal fit: the distribution is empty");
  const double mean = m1 / m0, var = std::max(m2 / m0 - mean * mean, 1e-30 * mean * mean);
  LogNormalFit out;
  out.b_moments = std::sqrt(std::log1p(var / (mean * mean)));
  out.a_moments = std::log(mean) - 0.5 * out.b_moments * out.b_moments;

  Data data{x, density, std::vector<double>(n, 1.0)};
  for (std::size_t i = 0; i < sigma.size(); ++i) {
    if (!(sigma[i] > 0)) throw ComputationError("log-normal fit: every sigma must be > 0");
    data.w[i] = 1.0 / sigma[i];
  }
  gsl_multifit_nlinear_fdf fdf{};
  fdf.f = residuals;
  fdf.df = jacobian;
  fdf.n = n;
  fdf.p = 2;
  fdf.params = &data;
  gsl_multifit_nlinear_parameters params = gsl_multifit_nlinear_default_parameters();
  gsl_multifit_nlinear_workspace* ws = gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &params, n, 2);
  gsl_vector* p0 = gsl_vector_alloc(2);
  gsl_matrix* cov = gsl_matrix_alloc(2, 2);
  gsl_vector_set(p0, 0, out.a_moments);
  gsl_vector_set(p0, 1, out.b_moments);
  gsl_error_handler_t* old = gsl_set_error_handler_off();
  int info = 0;
  gsl_multifit_nlinear_init(p0, &fdf, ws);
  const int status = gsl_multifit_nlinear_driver(200, 1e-12, 1e-12, 1e-14, nullptr, nullptr, &info, ws);
  const gsl_vector* p = gsl_multifit_nlinear_position(ws);
  gsl_matrix* J = gsl_multifit_nlinear_jac(ws);
  gsl_multifit_nlinear_covar(J, 0.0, cov);
  const gsl_vector* r = gsl_multifit_nlinear_residual(ws);
  double rss = 0;
  gsl_blas_ddot(r, r, &rss);
  out.a = gsl_vector_get(p, 0);
  out.b = std::abs(gsl_vector_get(p, 1));
  out.dof = static_cast<long>(n) - 2;
  out.rss = rss;
  // Unweighted: scale the covariance by the residual variance (no known point errors).
  const double scale = sigma.empty() ? (out.dof > 0 ? rss / out.dof : 0.0) : 1.0;
  out.a_se = std::sqrt(gsl_matrix_get(cov, 0, 0) * scale);
  out.b_se = std::sqrt(gsl_matrix_get(cov, 1, 1) * scale);
  out.cov_ab = gsl_matrix_get(cov, 0, 1) * scale;
  out.iterations = static_cast<long>(gsl_multifit_nlinear_niter(ws));
  out.converged = status == GSL_SUCCESS;
  out.status = gsl_strerror(status);
  double ymean = 0, sst = 0;
  for (std::size_t i = 0; i < n; ++i) ymean += density[i] * data.w[i];
  ymean /= n;
  for (std::size_t i = 0; i < n; ++i) sst += std::pow(density[i] * data.w[i] - ymean, 2);
  out.r2 = sst > 0 ? 1.0 - rss / sst : 0.0;
  gsl_set_error_handler(old);
  gsl_matrix_free(cov);
  gsl_vector_free(p0);
  gsl_multifit_nlinear_free(ws);
  return out;
}

}  // namespace needle::pbm
