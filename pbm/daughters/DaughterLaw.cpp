// See DaughterLaw.hpp.
#include "pbm/daughters/DaughterLaw.hpp"

#include <algorithm>

namespace needle::pbm {

// The fraction distribution restricted to [lo, hi] and renormalised.
struct DaughterLaw::Truncated {
  const FractionDistribution& f;
  double lo, hi, g_lo, p_lo, z;
  Truncated(const FractionDistribution& fd, double l, double h)
      : f(fd), lo(l), hi(h), g_lo(fd.cdf(l)), p_lo(fd.partialMean(l)), z(fd.cdf(h) - g_lo) {}
  double cdf(double y) const { return (f.cdf(std::clamp(y, lo, hi)) - g_lo) / z; }
  double partialMean(double y) const { return (f.partialMean(std::clamp(y, lo, hi)) - p_lo) / z; }
};

DaughterLaw::DaughterLaw(std::shared_ptr<const FractionDistribution> fraction, double min_fragment)
    : fraction_(std::move(fraction)), min_fragment_(min_fragment) {}

bool DaughterLaw::canBreak(double x) const {
  const double lo = std::max(0.0, min_fragment_ / x);
  const double hi = std::min(1.0, 1.0 - min_fragment_ / x);
  return hi > lo && fraction_->cdf(hi) - fraction_->cdf(lo) > 0;
}

DaughterLaw::Share DaughterLaw::fragments(double x, double a, double b) const {
  const Truncated g(*fraction_, std::max(0.0, min_fragment_ / x), std::min(1.0, 1.0 - min_fragment_ / x));
  const double ya = a / x, yb = b / x;
  // First daughter, fraction y: sizes v = x y in [a, b].
  const double c1 = g.cdf(yb) - g.cdf(ya);
  const double m1 = x * (g.partialMean(yb) - g.partialMean(ya)) - a * c1;
  // Second daughter, fraction 1 - y: v in [a, b] <=> y in [1 - b/x, 1 - a/x].
  const double c2 = g.cdf(1.0 - ya) - g.cdf(1.0 - yb);
  const double m2 = (x - a) * c2 - x * (g.partialMean(1.0 - ya) - g.partialMean(1.0 - yb));
  return {c1 + c2, m1 + m2};
}

}  // namespace needle::pbm
