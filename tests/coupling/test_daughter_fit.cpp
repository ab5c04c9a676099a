// The truncated-Gaussian daughter fit (coupling/fit/DaughterFit.cpp) on samples drawn from known
// truncated normals: every fit converges, and the estimates scatter about the truth as their
// standard errors say.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <vector>

#include "coupling/fit/DaughterFit.hpp"

using namespace needle::coupling;

namespace {

// n daughter fractions from N(mean, sd) truncated to [1/AR, 1 − 1/AR], parents AR 6–12 (a
// fragment of at least one diameter, as the extraction's min_fragment 1).
void draw(std::mt19937_64& rng, long n, double mean, double sd, std::vector<double>& y, std::vector<double>& ar) {
  std::normal_distribution<double> g(mean, sd);
  std::uniform_real_distribution<double> parent(6.0, 12.0);
  y.clear(), ar.clear();
  while (static_cast<long>(y.size()) < n) {
    const double a = parent(rng), f = g(rng);
    if (f < 1.0 / a || f > 1.0 - 1.0 / a) continue;  // rejection: the truncated normal
    y.push_back(f);
    ar.push_back(a);
  }
}

}  // namespace

TEST_CASE("the daughter fit converges on every sample and its errors are honest", "[coupling][oracle]") {
  std::mt19937_64 rng(20191);
  std::vector<double> y, ar;
  int fits = 0, unconverged = 0, mean_within = 0, sd_within = 0;
  double z_mean_sum = 0;
  for (long n : {30L, 100L, 400L, 2000L})
    for (double sd : {0.11, 0.16, 0.25})
      for (int k = 0; k < 20; ++k) {
        draw(rng, n, 0.5, sd, y, ar);
        const GaussianFit f = fitTruncatedGaussian(y, ar, 1.0, 30, false);
        ++fits;
        unconverged += !f.converged;
        const double zm = (f.mean - 0.5) / f.mean_se, zs = (f.sd - sd) / f.sd_se;
        z_mean_sum += zm;
        mean_within += std::abs(zm) < 2;
        sd_within += std::abs(zs) < 2;
      }
  INFO(fits << " fits");
  CHECK(unconverged == 0);
  // Within two standard errors about 95 % of the time (binomial sd 1.6 % of 240 fits; the sd's
  // likelihood is skewed at 30 events, so a little less there).
  CHECK(mean_within >= 0.91 * fits);
  CHECK(sd_within >= 0.89 * fits);
  CHECK(std::abs(z_mean_sum / fits) < 0.2);  // no bias beyond the noise (sd of the mean z: 0.065)
}
