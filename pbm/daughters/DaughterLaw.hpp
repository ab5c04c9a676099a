// Fragments of one binary break of a parent of size x: the daughter fraction distribution
// truncated to [m/x, 1 - m/x] (m: the smallest possible fragment, e.g. AR 1 for a sphere),
// symmetrised over the two daughters. Integrals are closed-form so that the fixed-pivot
// matrix conserves count and length to round-off.
#pragma once
#include <memory>

#include "pbm/daughters/FractionDistribution.hpp"

namespace needle::pbm {

class DaughterLaw {
 public:
  DaughterLaw(std::shared_ptr<const FractionDistribution> fraction, double min_fragment);

  // Whether a parent of size x can split into two fragments no smaller than min_fragment.
  bool canBreak(double x) const;

  struct Share {
    double count;           // ∫_a^b β(v|x) dv
    double moment_about_a;  // ∫_a^b (v - a) β(v|x) dv
  };
  // Fragments with sizes in [a, b] from one break of a parent of size x (canBreak(x) required).
  Share fragments(double x, double a, double b) const;

  double minFragment() const { return min_fragment_; }
  const FractionDistribution& fraction() const { return *fraction_; }

 private:
  struct Truncated;
  std::shared_ptr<const FractionDistribution> fraction_;
  double min_fragment_;
};

}  // namespace needle::pbm
