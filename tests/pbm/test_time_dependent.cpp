// S_i(t) = k(t) s_i: the run in t must equal the autonomous run (rates s_i) at τ = ∫ k dt.
// For S = A W^p exp(c x) per unit W with W = ω σ t: k = (ωσ)^{p+1} t^p, τ = (ωσ t)^{p+1}/(p+1).
// Also checks S = 0 at t = 0, and a negative p (as DEM fits give) from W0 > 0:
// tau = (W^{p+1} - W0^{p+1})/(p+1).
#include <catch2/catch.hpp>

#include "pbm/PbmTestSupport.hpp"

using namespace needle;
using namespace needle::pbm;
using namespace needle::pbm::test;

namespace {
// The largest difference, as a share of the total number, between the timed run at times t and
// the autonomous run at the matching tau, both integrated tightly.
double differenceInTau(const BreakageModel& timed, const BreakageModel& autonomous, const std::vector<double>& N0,
                       const std::vector<double>& t, const std::vector<double>& tau) {
  SolverOptions o;
  o.rtol = 1e-10;
  o.atol = 1e-14 * total(N0);
  const auto a = integrate(timed, N0, t, o);
  const auto b = integrate(autonomous, N0, tau, o);
  double err = 0;
  for (std::size_t k = 0; k < t.size(); ++k)
    for (std::size_t i = 0; i < N0.size(); ++i) err = std::max(err, std::abs(a.N(k, i) - b.N(k, i)));
  return err / total(N0);
}
}  // namespace

TEST_CASE("time-dependent rates equal the autonomous run in tau", "[pbm][oracle]") {
  const SizeGrid g = SizeGrid::uniform(SizeVariable::AspectRatio, 0.9, 20.9, 50);
  const nlohmann::json daughters = {{"form", "gaussian"}, {"mean", 0.5}, {"sd", 0.11}, {"min_fragment", 1.0}};
  const WorkRate work{4.71238898038469, 4.38e-4};
  for (double p : {0.5, 1.0, 2.0}) {
    const BreakageModel timed = makeModel(
        kernelsJson({{"form", "work_power_exp"}, {"A", 0.055}, {"p", p}, {"c", 0.5}}, daughters, "aspect_ratio"), g, work);
    const BreakageModel autonomous = makeModel(
        kernelsJson({{"form", "work_power_exp"}, {"A", 0.055}, {"p", 0.0}, {"c", 0.5}}, daughters, "aspect_ratio"), g,
        WorkRate{1.0, 1.0});
    std::vector<double> S(50);
    timed.rates(0.0, S);
    CHECK(*std::max_element(S.begin(), S.end()) == 0.0);  // no breakage before work is done
    std::vector<double> N0(50);
    for (std::size_t i = 0; i < 50; ++i) N0[i] = 100 * std::exp(-0.5 * std::pow((g.pivots[i] - 12) / 2, 2));
    const std::vector<double> t{0, 10, 50, 150, 400, 750};
    std::vector<double> tau;
    for (double ti : t) tau.push_back(std::pow(work.work(ti), p + 1) / (p + 1));
    const double err = differenceInTau(timed, autonomous, N0, t, tau);
    INFO("p = " << p << ": max difference " << err << " of the total");
    CHECK(err < 1e-7);
  }
}

TEST_CASE("a negative power of W from work already done equals the autonomous run in tau", "[pbm][oracle]") {
  const SizeGrid g = SizeGrid::uniform(SizeVariable::AspectRatio, 0.5, 11.5, 11);
  const nlohmann::json daughters = {{"form", "gaussian"}, {"mean", 0.5}, {"sd", 0.16}, {"min_fragment", 1.0}};
  const double p = -0.31, W0 = 0.05;
  const WorkRate work{4.71238898038469, 4.38e-4, W0};
  const BreakageModel timed = makeModel(
      kernelsJson({{"form", "work_power_exp"}, {"A", 5.2}, {"p", p}, {"c", -0.035}}, daughters, "aspect_ratio"), g, work);
  const BreakageModel autonomous = makeModel(
      kernelsJson({{"form", "work_power_exp"}, {"A", 5.2}, {"p", 0.0}, {"c", -0.035}}, daughters, "aspect_ratio"), g,
      WorkRate{1.0, 1.0});
  std::vector<double> N0(11, 0.0);
  N0[10] = 1000;
  const std::vector<double> t{0, 5, 30, 100, 400};
  std::vector<double> tau;
  for (double ti : t) tau.push_back((std::pow(work.work(ti), p + 1) - std::pow(W0, p + 1)) / (p + 1));
  const double err = differenceInTau(timed, autonomous, N0, t, tau);
  INFO("max difference " << err << " of the total");
  CHECK(err < 1e-7);
  SolverOptions o;
  CHECK(integrate(timed, N0, t, o).N(4, 10) < 0.5 * N0[10]);  // it did break
}
