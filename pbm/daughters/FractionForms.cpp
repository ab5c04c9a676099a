// See FractionForms.hpp.
#include "pbm/daughters/FractionForms.hpp"

#include <gsl/gsl_cdf.h>
#include <gsl/gsl_randist.h>

#include <algorithm>
#include <stdexcept>

namespace needle::pbm {

double UniformFraction::cdf(double y) const { return std::clamp(y, 0.0, 1.0); }
double UniformFraction::partialMean(double y) const {
  const double c = std::clamp(y, 0.0, 1.0);
  return 0.5 * c * c;
}

GaussianFraction::GaussianFraction(double mean, double sd) : mean_(mean), sd_(sd) {}

double GaussianFraction::cdf(double y) const { return gsl_cdf_gaussian_P(y - mean_, sd_); }

// ∫_{-inf}^{y} u φ((u-μ)/s)/s du = μ Φ(z) − s φ(z), z = (y − μ)/s.
double GaussianFraction::partialMean(double y) const {
  return mean_ * gsl_cdf_gaussian_P(y - mean_, sd_) - sd_ * sd_ * gsl_ran_gaussian_pdf(y - mean_, sd_);
}

TableFraction::TableFraction(std::vector<double> edges, std::vector<double> density)
    : edges_(std::move(edges)), density_(std::move(density)) {
  if (edges_.size() != density_.size() + 1 || density_.empty())
    throw std::invalid_argument("fraction table: need one more edge than densities");
  double total = 0;
  for (std::size_t k = 0; k < density_.size(); ++k) total += density_[k] * (edges_[k + 1] - edges_[k]);
  if (!(total > 0)) throw std::invalid_argument("fraction table: total probability must be > 0");
  for (double& d : density_) d /= total;
  cdf_at_edge_.assign(edges_.size(), 0.0);
  mean_at_edge_.assign(edges_.size(), 0.0);
  for (std::size_t k = 0; k < density_.size(); ++k) {
    const double lo = edges_[k], hi = edges_[k + 1];
    cdf_at_edge_[k + 1] = cdf_at_edge_[k] + density_[k] * (hi - lo);
    mean_at_edge_[k + 1] = mean_at_edge_[k] + density_[k] * 0.5 * (hi * hi - lo * lo);
  }
}

double TableFraction::cdf(double y) const {
  if (y <= edges_.front()) return 0.0;
  if (y >= edges_.back()) return cdf_at_edge_.back();
  const std::size_t k = std::upper_bound(edges_.begin(), edges_.end(), y) - edges_.begin() - 1;
  return cdf_at_edge_[k] + density_[k] * (y - edges_[k]);
}

double TableFraction::partialMean(double y) const {
  if (y <= edges_.front()) return 0.0;
  if (y >= edges_.back()) return mean_at_edge_.back();
  const std::size_t k = std::upper_bound(edges_.begin(), edges_.end(), y) - edges_.begin() - 1;
  return mean_at_edge_[k] + density_[k] * 0.5 * (y * y - edges_[k] * edges_[k]);
}

}  // namespace needle::pbm
