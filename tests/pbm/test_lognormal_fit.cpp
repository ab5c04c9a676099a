// GSL log-normal fit round trips: exact synthetic data gives the parameters back; noisy data
// (known sigma, GSL's RNG) gives them within three standard errors, and the standard errors
// shrink as 1/sqrt(points).
#include <catch2/catch.hpp>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "pbm/fit/LogNormalFit.hpp"

using namespace needle::pbm;

TEST_CASE("log-normal fit recovers exact parameters", "[pbm][fit]") {
  for (auto [a, b] : {std::pair{1.0, 0.5}, std::pair{3.6, 0.3}, std::pair{0.2, 0.8}}) {
    std::vector<double> x, f;
    for (int i = 1; i <= 200; ++i) {
      x.push_back(std::exp(a) * 4.0 * i / 200.0);
      f.push_back(logNormalDensity(x.back(), a, b));
    }
    const LogNormalFit fit = fitLogNormal(x, f);
    CHECK(fit.converged);
    CHECK(fit.a == Approx(a).margin(1e-8));
    CHECK(fit.b == Approx(b).margin(1e-8));
    CHECK(fit.r2 == Approx(1.0).margin(1e-12));
  }
}

TEST_CASE("log-normal fit with noise: within 3 standard errors, errors shrink as 1/sqrt(n)", "[pbm][fit]") {
  gsl_rng* rng = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(rng, 2019);
  const double a = 1.2, b = 0.45, noise = 0.01;
  std::vector<double> se_a;
  int covered = 0, trials = 0;
  for (int n : {50, 200, 800}) {
    for (int rep = 0; rep < 20; ++rep) {
      std::vector<double> x, f, s;
      for (int i = 1; i <= n; ++i) {
        x.push_back(0.2 + 10.0 * i / n);
        f.push_back(logNormalDensity(x.back(), a, b) + gsl_ran_gaussian(rng, noise));
        s.push_back(noise);
      }
      const LogNormalFit fit = fitLogNormal(x, f, s);
      REQUIRE(fit.converged);
      covered += std::abs(fit.a - a) < 3 * fit.a_se && std::abs(fit.b - b) < 3 * fit.b_se ? 1 : 0;
      ++trials;
      if (rep == 0) se_a.push_back(fit.a_se);
      // chi^2 per degree of freedom near 1 for correctly weighted data.
      CHECK(fit.rss / fit.dof == Approx(1.0).margin(0.5));
    }
  }
  gsl_rng_free(rng);
  // 3 sigma on two parameters: P(both inside) ~ 0.995; allow one miss in 60.
  CHECK(covered >= trials - 1);
  CHECK(se_a[0] / se_a[1] == Approx(2.0).epsilon(0.1));  // 4x the points: half the error
  CHECK(se_a[1] / se_a[2] == Approx(2.0).epsilon(0.1));
}
