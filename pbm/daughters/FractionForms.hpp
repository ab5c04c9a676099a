// The daughter fraction forms a kernels file can name: uniform_binary, gaussian, fraction_table.
#pragma once
#include <memory>
#include <vector>

#include "common/json/JsonInput.hpp"
#include "pbm/daughters/FractionDistribution.hpp"

namespace needle::pbm {

// b(x|y) = 2/y: each daughter's fraction uniform on [0, 1] (Ziff & McGrady 1985).
class UniformFraction final : public FractionDistribution {
 public:
  double cdf(double y) const override;
  double partialMean(double y) const override;
  std::string form() const override { return "uniform_binary"; }
  nlohmann::json parameters() const override { return nlohmann::json::object(); }
};

// Normal fraction (mean, sd) before truncation to the possible fragments (paper Fig. 20: 0.5, 0.11).
class GaussianFraction final : public FractionDistribution {
 public:
  GaussianFraction(double mean, double sd);
  double cdf(double y) const override;
  double partialMean(double y) const override;
  std::string form() const override { return "gaussian"; }
  nlohmann::json parameters() const override { return {{"mean", mean_}, {"sd", sd_}}; }
  double mean() const { return mean_; }
  double sd() const { return sd_; }

 private:
  double mean_, sd_;
};

// Piecewise-constant fraction density on bins (a histogram of daughter fractions).
class TableFraction final : public FractionDistribution {
 public:
  TableFraction(std::vector<double> edges, std::vector<double> density);  // normalises
  double cdf(double y) const override;
  double partialMean(double y) const override;
  std::string form() const override { return "fraction_table"; }
  nlohmann::json parameters() const override { return {{"edges", edges_}, {"density", density_}}; }

 private:
  std::vector<double> edges_, density_, cdf_at_edge_, mean_at_edge_;
};

}  // namespace needle::pbm
