// Conservation and positivity: total length constant, dM0/dt = Σ_j (Σ_i b_ij − 1) S_j N_j,
// N >= −1e-14 x total, over rates scaled by 1 to 1e8, empty classes, extreme starts, 1000 classes.
#include <catch2/catch.hpp>

#include <random>

#include "pbm/PbmTestSupport.hpp"

using namespace needle;
using namespace needle::pbm;
using namespace needle::pbm::test;

namespace {
const nlohmann::json kGaussian = {{"form", "gaussian"}, {"mean", 0.5}, {"sd", 0.11}, {"min_fragment", 1.0}};

struct RunChecks {
  double length_drift = 0, min_N = 0, total0 = 0;
};

RunChecks runAndCheck(const BreakageModel& m, const std::vector<double>& N0, const std::vector<double>& times,
                      double rtol = 1e-8) {
  SolverOptions o;
  o.rtol = rtol;
  const auto tr = integrate(m, N0, times, o);
  RunChecks c;
  c.total0 = total(N0);
  const double L0 = lengthOf(N0, m.grid());
  for (std::size_t k = 0; k < times.size(); ++k) {
    const auto row = tr.N.row(static_cast<Eigen::Index>(k));
    c.length_drift = std::max(c.length_drift, std::abs(lengthOf(row, m.grid()) - L0) / L0);
    c.min_N = std::min(c.min_N, row.minCoeff());
  }
  return c;
}

SizeGrid paperGrid(std::size_t n) { return SizeGrid::uniform(SizeVariable::AspectRatio, 0.9, 20.9, n); }

nlohmann::json paperKernels(double A = 0.055) {
  return kernelsJson({{"form", "work_power_exp"}, {"A", A}, {"p", 0.5}, {"c", 0.5}}, kGaussian, "aspect_ratio");
}

const WorkRate kWork{4.71238898038469, 4.38e-4};
}  // namespace

TEST_CASE("right-hand side: dM0/dt and dM1/dt from the daughter sums", "[pbm][conservation]") {
  const SizeGrid g = paperGrid(60);
  const BreakageModel m = makeModel(paperKernels(), g, kWork);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 100);
  std::vector<double> N(60), dN(60), S(60);
  for (double& v : N) v = u(rng);
  const double t = 123.0;
  m.rhs(t, N.data(), dN.data());
  m.rates(t, S);
  double dM0 = 0, dM1 = 0, expected = 0, scale = 0;
  for (std::size_t j = 0; j < 60; ++j) {
    dM0 += dN[j];
    dM1 += dN[j] * g.pivots[j];
    expected += (m.daughters().b.col(j).sum() - 1.0) * S[j] * N[j];
    scale += S[j] * N[j];
  }
  CHECK(dM0 == Approx(expected).epsilon(1e-13));
  CHECK(std::abs(dM1) < 1e-13 * scale * g.pivots.back());
}

TEST_CASE("M0(t) - M0(0) equals the time integral of sum_j (sum_i b_ij - 1) S_j N_j", "[pbm][conservation]") {
  // Keep-length leaks make sum_i b_ij < 2 for some classes; the identity holds all the same.
  const SizeGrid g = SizeGrid::uniform(SizeVariable::Length, 0.5, 40.5, 40);
  const BreakageModel m = makeModel(kernelsJson(powerLaw(1, 1), uniformBinary()), g);
  std::vector<double> N0(40, 0.0);
  N0[39] = 1.0;
  N0[20] = 2.0;
  SolverOptions o;
  o.rtol = 1e-11;
  o.atol = 1e-16;
  const int intervals = 400;  // Simpson's rule on the outputs
  const double T = 0.2;
  std::vector<double> times(intervals + 1);
  for (int k = 0; k <= intervals; ++k) times[k] = T * k / intervals;
  const auto tr = integrate(m, N0, times, o);
  std::vector<double> S(40);
  m.rates(0, S);
  auto source = [&](int k) {
    double s = 0;
    for (std::size_t j = 0; j < 40; ++j) s += (m.daughters().b.col(j).sum() - 1.0) * S[j] * tr.N(k, j);
    return s;
  };
  double integral = source(0) + source(intervals);
  for (int k = 1; k < intervals; ++k) integral += (k % 2 ? 4.0 : 2.0) * source(k);
  integral *= T / intervals / 3.0;
  const double dM0 = tr.N.row(intervals).sum() - tr.N.row(0).sum();
  CHECK(dM0 == Approx(integral).epsilon(1e-8));
}

TEST_CASE("paper kernels: length conserved to 1e-10, N >= -1e-14 total", "[pbm][conservation]") {
  for (std::size_t n : {25, 100, 400}) {
    const SizeGrid g = paperGrid(n);
    const BreakageModel m = makeModel(paperKernels(), g, kWork);
    std::vector<double> N0(n);
    for (std::size_t i = 0; i < n; ++i) N0[i] = 16200.0 * std::exp(-0.5 * std::pow((g.pivots[i] - 12) / 2, 2));
    std::vector<double> times;
    for (int k = 0; k <= 30; ++k) times.push_back(25.0 * k);
    const RunChecks c = runAndCheck(m, N0, times);
    INFO(n << " classes: drift " << c.length_drift << ", min N " << c.min_N);
    CHECK(c.length_drift <= 1e-10);
    CHECK(c.min_N >= -1e-14 * c.total0);
  }
}

TEST_CASE("rates scaled by 1 to 1e8 stay conservative and non-negative", "[pbm][conservation][stiff]") {
  const SizeGrid g = paperGrid(100);
  std::vector<double> N0(100);
  for (std::size_t i = 0; i < 100; ++i) N0[i] = 1.0 + (i % 7);
  for (double scale : {1.0, 1e2, 1e4, 1e6, 1e8}) {
    const BreakageModel m = makeModel(paperKernels(0.055 * scale), g, kWork);
    const RunChecks c = runAndCheck(m, N0, {0, 1, 10, 100, 750});
    INFO("scale " << scale << ": drift " << c.length_drift << ", min N " << c.min_N);
    CHECK(c.length_drift <= 1e-10);
    CHECK(c.min_N >= -1e-14 * c.total0);
  }
}

TEST_CASE("edge cases: empty classes; smallest or largest class only; 1000 classes", "[pbm][conservation]") {
  SECTION("only the smallest class: it cannot break and stays constant") {
    const SizeGrid g = paperGrid(100);
    const BreakageModel m = makeModel(paperKernels(), g, kWork);
    std::vector<double> N0(100, 0.0);
    N0[0] = 500.0;
    SolverOptions o;
    const auto tr = integrate(m, N0, std::vector<double>{0, 100, 750}, o);
    CHECK(tr.N(2, 0) == 500.0);
    CHECK(tr.N.row(2).tail(99).cwiseAbs().maxCoeff() == 0.0);
  }
  SECTION("only the smallest class with uniform daughters kept by length: b_00 = 1, constant") {
    const SizeGrid g = SizeGrid::uniform(SizeVariable::Length, 1.0, 11.0, 10);
    const BreakageModel m = makeModel(kernelsJson(powerLaw(1, 1), uniformBinary()), g);
    CHECK(m.daughters().b(0, 0) == Approx(1.0).epsilon(1e-14));
    std::vector<double> N0(10, 0.0);
    N0[0] = 3.0;
    const auto tr = integrate(m, N0, std::vector<double>{0, 10, 100}, SolverOptions{});
    CHECK(tr.N(2, 0) == Approx(3.0).epsilon(1e-12));
  }
  SECTION("only the largest class, many empty classes between") {
    const SizeGrid g = paperGrid(100);
    const BreakageModel m = makeModel(paperKernels(), g, kWork);
    std::vector<double> N0(100, 0.0);
    N0[99] = 1.0;
    const RunChecks c = runAndCheck(m, N0, {0, 1, 10, 100, 750});
    CHECK(c.length_drift <= 1e-10);
    CHECK(c.min_N >= -1e-14 * c.total0);
  }
  SECTION("1000 classes") {
    const SizeGrid g = paperGrid(1000);
    const BreakageModel m = makeModel(paperKernels(), g, kWork);
    std::vector<double> N0(1000);
    for (std::size_t i = 0; i < 1000; ++i) N0[i] = std::exp(-0.5 * std::pow((g.pivots[i] - 12) / 2, 2));
    const RunChecks c = runAndCheck(m, N0, {0, 10, 100, 750}, 1e-6);
    CHECK(c.length_drift <= 1e-10);
    CHECK(c.min_N >= -1e-14 * c.total0);
  }
}
