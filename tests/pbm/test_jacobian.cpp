// The analytic Jacobian J_ij = (b_ij − δ_ij) S_j against central finite differences of the RHS.
#include <catch2/catch.hpp>

#include <random>

#include "pbm/PbmTestSupport.hpp"

using namespace needle;
using namespace needle::pbm;
using namespace needle::pbm::test;

TEST_CASE("analytic Jacobian equals finite differences of the right-hand side", "[pbm]") {
  const SizeGrid g = SizeGrid::geometric(SizeVariable::AspectRatio, 0.8, 25.0, 40);
  const nlohmann::json daughters = {{"form", "gaussian"}, {"mean", 0.45}, {"sd", 0.15}, {"min_fragment", 1.0}};
  const BreakageModel m = makeModel(
      kernelsJson({{"form", "work_power_exp"}, {"A", 0.055}, {"p", 0.5}, {"c", 0.5}}, daughters, "aspect_ratio"), g,
      WorkRate{4.7, 4.38e-4});
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 10);
  std::vector<double> N(40), S(40), fp(40), fm(40);
  for (double& v : N) v = u(rng);
  const double t = 300;
  m.rates(t, S);
  double worst = 0, scale = 0;
  for (std::size_t j = 0; j < 40; ++j) {
    const double h = 1e-4 * std::max(1.0, N[j]);
    auto Np = N, Nm = N;
    Np[j] += h;
    Nm[j] -= h;
    m.rhs(t, Np.data(), fp.data());
    m.rhs(t, Nm.data(), fm.data());
    for (std::size_t i = 0; i < 40; ++i) {
      const double fd = (fp[i] - fm[i]) / (2 * h);
      const double analytic = i <= j ? m.jacobian(i, j, S) : 0.0;
      worst = std::max(worst, std::abs(fd - analytic));
      scale = std::max(scale, std::abs(analytic));
    }
  }
  // The RHS is linear in N, so central differences are exact up to round-off.
  CHECK(worst <= 1e-9 * scale);
}
