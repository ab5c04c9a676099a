// The fixed-pivot PBM against the Ziff–McGrady exact solutions (S = x, b = 2/y), with grid
// refinement: the smooth moments and the density converge at second order; the below-grid
// rule decides what happens to the count (first-order leak, or kept).
#include <catch2/catch.hpp>

#include "oracles/ZiffMcGrady.hpp"
#include "pbm/PbmTestSupport.hpp"

using namespace needle;
using namespace needle::pbm;
using namespace needle::pbm::test;

namespace {
SolverOptions tight() {
  SolverOptions o;
  o.rtol = 1e-11;
  o.atol = 1e-16;
  return o;
}

struct DeltaErrors {
  double M1, M2, M3, density, M0;
};

// δ at l = 1 in the top class; pivots at i h, i = 1..n.
DeltaErrors deltaStart(int n, double t) {
  const double l = 1.0, h = l / n;
  const SizeGrid g = SizeGrid::uniform(SizeVariable::Length, 0.5 * h, l + 0.5 * h, n);
  const BreakageModel m = makeModel(kernelsJson(powerLaw(1, 1), uniformBinary()), g);
  std::vector<double> N0(n, 0.0);
  N0.back() = 1.0;
  const std::vector<double> times{0.0, t};
  const auto tr = integrate(m, N0, times, tight());
  const oracles::ZiffMcGradyDelta z{l};
  DeltaErrors e{};
  double m0 = 0, m1 = 0, m2 = 0, m3 = 0;
  for (int i = 0; i < n; ++i) {
    const double Ni = tr.N(1, i), x = g.pivots[i];
    m0 += Ni;
    m1 += Ni * x;
    m2 += Ni * x * x;
    m3 += Ni * x * x * x;
    if (i < n - 1) e.density += std::abs(Ni / g.width(i) - z.density(x, t)) * g.width(i);
  }
  e.M0 = m0 - z.M0(t);
  e.M1 = m1 - z.moment(1, t);
  e.M2 = m2 - z.moment(2, t);
  e.M3 = m3 - z.moment(3, t);
  return e;
}

struct ExpErrors {
  double cells, M0, M2;
};

// n0 = e^{−x} on [0, 30], cell integrals at t = 0, below-grid fragments kept whole.
ExpErrors exponentialStart(int n, double t) {
  const SizeGrid g = SizeGrid::uniform(SizeVariable::Length, 0.0, 30.0, n);
  const BreakageModel m = makeModel(kernelsJson(powerLaw(1, 1), uniformBinary()), g, {}, BelowGrid::KeepCount);
  const oracles::ZiffMcGradyExponential z;
  std::vector<double> N0(n);
  for (int i = 0; i < n; ++i) N0[i] = z.numberIn(g.edges[i], g.edges[i + 1], 0.0);
  const std::vector<double> times{0.0, t};
  const auto tr = integrate(m, N0, times, tight());
  ExpErrors e{};
  double m0 = 0, m2 = 0;
  for (int i = 0; i < n; ++i) {
    const double Ni = tr.N(1, i);
    e.cells += std::abs(Ni - z.numberIn(g.edges[i], g.edges[i + 1], t));
    m0 += Ni;
    m2 += Ni * g.pivots[i] * g.pivots[i];
  }
  e.M0 = m0 - z.moment(0, t);
  e.M2 = m2 - z.moment(2, t);
  return e;
}
}  // namespace

TEST_CASE("Ziff-McGrady delta start: length exact, moments and density second order", "[pbm][oracle]") {
  for (double t : {1.0, 5.0}) {
    const DeltaErrors c = deltaStart(50, t), m = deltaStart(100, t), f = deltaStart(200, t);
    INFO("t = " << t);
    CHECK(std::abs(f.M1) < 1e-12);  // the fixed pivot keeps length exactly
    // Observed orders over 50 -> 100 -> 200 classes; the asymptotic ratio is 4.00 +- 0.02.
    CHECK(orderOf(c.M2, m.M2) == Approx(2.0).margin(0.1));
    CHECK(orderOf(m.M2, f.M2) == Approx(2.0).margin(0.1));
    CHECK(orderOf(m.M3, f.M3) == Approx(2.0).margin(0.1));
    CHECK(orderOf(m.density, f.density) == Approx(2.0).margin(0.1));
    // keep_length: fragments below the smallest pivot (size h) lose count at rate ~ h M0.
    CHECK(f.M0 < 0);
    CHECK(orderOf(m.M0, f.M0) == Approx(1.0).margin(0.1));
  }
  // Absolute size at 200 classes, t = 1 (measured 6.8e-6).
  CHECK(std::abs(deltaStart(200, 1.0).M2) < 1e-5);
}

TEST_CASE("Ziff-McGrady exponential start: cell numbers second order with count kept", "[pbm][oracle]") {
  for (double t : {1.0, 3.0}) {
    const ExpErrors c = exponentialStart(100, t), m = exponentialStart(200, t), f = exponentialStart(400, t);
    INFO("t = " << t);
    CHECK(orderOf(c.cells, m.cells) == Approx(2.0).margin(0.1));
    CHECK(orderOf(m.cells, f.cells) == Approx(2.0).margin(0.1));
    CHECK(orderOf(m.M0, f.M0) == Approx(2.0).margin(0.1));
    CHECK(orderOf(m.M2, f.M2) == Approx(2.0).margin(0.2));
    CHECK(std::abs(f.M0) < 0.005 * (1.0 + t));  // M0 = 1 + t exactly
  }
}
