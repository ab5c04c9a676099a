// CVODE against the exact solution of the discrete system (Reid 1965) for distinct rates,
// including S ∝ exp(0.5 AR) spanning more than eight orders of magnitude.
#include <catch2/catch.hpp>

#include "oracles/ReidSolution.hpp"
#include "pbm/PbmTestSupport.hpp"

using namespace needle;
using namespace needle::pbm;
using namespace needle::pbm::test;

namespace {
// Largest error over classes and times, relative to the initial total number.
double maxError(const BreakageModel& m, const std::vector<double>& N0, const std::vector<double>& times,
                const SolverOptions& o) {
  const oracles::ReidSolution exact(systemMatrix(m, 0.0), N0);
  const auto tr = integrate(m, N0, times, o);
  double err = 0;
  for (std::size_t k = 0; k < times.size(); ++k) {
    const auto ref = exact.at(times[k]);
    for (std::size_t i = 0; i < m.size(); ++i) err = std::max(err, std::abs(tr.N(k, i) - ref[i]));
  }
  return err / total(N0);
}
}  // namespace

TEST_CASE("Reid exact solution: power-law rates with Gaussian daughters", "[pbm][oracle]") {
  const SizeGrid g = SizeGrid::uniform(SizeVariable::AspectRatio, 0.5, 20.5, 20);  // integer classes 1..20
  const auto k = kernelsJson(powerLaw(0.01, 2.0), {{"form", "gaussian"}, {"mean", 0.5}, {"sd", 0.11}, {"min_fragment", 1.0}},
                             "aspect_ratio");
  // AR 1 and 2 cannot break (min_fragment 1): λ = 0 twice, but neither feeds the other.
  const BreakageModel m = makeModel(k, g);
  std::vector<double> N0(20, 0.0);
  for (int i = 10; i < 20; ++i) N0[i] = 100.0 + i;
  SolverOptions o;
  o.rtol = 1e-10;
  o.atol = 1e-14 * total(N0);
  REQUIRE_FALSE(m.daughters().breakable[0]);
  REQUIRE_FALSE(m.daughters().breakable[1]);
  REQUIRE(m.daughters().breakable[2]);
  CHECK(maxError(m, N0, {0, 1, 5, 20, 100, 1000}, o) < 1e-8);
}

TEST_CASE("Reid exact solution: S = exp(0.5 AR), stiffness ratio above 1e8", "[pbm][oracle][stiff]") {
  // 40 integer AR classes, uniform binary daughters, S_i = 1e-6 exp(0.5 AR_i) per second.
  const SizeGrid g = SizeGrid::uniform(SizeVariable::AspectRatio, 0.5, 40.5, 40);
  const nlohmann::json rate = {{"form", "work_power_exp"}, {"A", 1e-6}, {"p", 0.0}, {"c", 0.5}};
  const BreakageModel m = makeModel(kernelsJson(rate, uniformBinary(), "aspect_ratio"), g, WorkRate{1.0, 1.0});
  std::vector<double> S(40);
  m.rates(0, S);
  REQUIRE(S.back() / S.front() > 1e8);
  std::vector<double> N0(40, 0.0);
  N0.back() = 1000.0;
  N0[30] = 500.0;
  const std::vector<double> times{0, 1e-6, 1e-3, 1, 10, 1e2, 1e3, 1e4, 1e5};
  for (const char* solver : {"triangular", "dense", "klu"})
    for (double rtol : {1e-6, 1e-8, 1e-10}) {
      SolverOptions o;
      o.rtol = rtol;
      o.atol = 1e-14 * total(N0);
      o.linear_solver = solver;
      const double err = maxError(m, N0, times, o);
      INFO(solver << ", rtol = " << rtol << ", error = " << err);
      CHECK(err < 100 * rtol);  // global error a small multiple of the local tolerance
    }
}
