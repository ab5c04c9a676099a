// Distribution of one daughter's length fraction y = x_daughter / x_parent of a binary break;
// the other daughter has 1 - y, so length is conserved by construction.
#pragma once
#include <nlohmann/json.hpp>

#include <string>

namespace needle::pbm {

class FractionDistribution {
 public:
  virtual ~FractionDistribution() = default;
  // Untruncated cumulative distribution and partial mean ∫_{-inf}^{y} u g(u) du; DaughterLaw
  // truncates them to the physically possible fractions.
  virtual double cdf(double y) const = 0;
  virtual double partialMean(double y) const = 0;
  virtual std::string form() const = 0;
  virtual nlohmann::json parameters() const = 0;
};

}  // namespace needle::pbm
