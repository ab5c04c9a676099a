// Least-squares fit of the log-normal density of paper Eq. 13,
//   f(x; a, b) = exp(−(ln x − a)² / (2 b²)) / (x b √(2π)),
// to a number density per unit size, with GSL's trust-region Levenberg–Marquardt.
#pragma once
#include <span>
#include <string>

namespace needle::pbm {

struct LogNormalFit {
  double a = 0, b = 0;         // fitted parameters
  double a_se = 0, b_se = 0;   // standard errors from the covariance, scaled by rss/dof when unweighted
  double cov_ab = 0;
  double a_moments = 0, b_moments = 0;  // the log-normal with the data's mean and variance (start point)
  double rss = 0;              // residual sum of squares (weighted when sigma given)
  double r2 = 0;               // coefficient of determination
  long dof = 0;
  long iterations = 0;
  bool converged = false;
  std::string status;
};

double logNormalDensity(double x, double a, double b);

// x: pivots; density: number per unit size, normalised or not; sigma: optional standard
// deviation of each point (weights 1/sigma²); empty for an unweighted fit.
LogNormalFit fitLogNormal(std::span<const double> x, std::span<const double> density, std::span<const double> sigma = {});

}  // namespace needle::pbm
