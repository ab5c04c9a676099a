// Build-time conservation of b_ij: Σ_i b_ij = 2 and Σ_i x_i b_ij = x_j to 1e-12 wherever all
// fragments lie in the grid, on uniform and geometric grids and for every daughter form;
// leaks below the grid reported as the rule says; bad tables refused naming the class.
#include <catch2/catch.hpp>

#include "common/errors/InputError.hpp"
#include "pbm/PbmTestSupport.hpp"

using namespace needle;
using namespace needle::pbm;
using namespace needle::pbm::test;

namespace {
void checkSums(const BreakageModel& m, double tol = 1e-12) {
  const auto& d = m.daughters();
  const auto& x = m.grid().pivots;
  std::size_t checked = 0;
  for (std::size_t j = 0; j < m.size(); ++j) {
    if (!d.breakable[j]) {
      CHECK(d.b(j, j) == 1.0);
      CHECK(d.b.col(j).sum() == 1.0);
      continue;
    }
    double length = 0;
    for (std::size_t i = 0; i <= j; ++i) length += x[i] * d.b(i, j);
    // Length is kept for every class under keep_length, leak or not.
    CHECK(std::abs(length / x[j] - 1.0) <= tol);
    if (d.below_grid[j] == 0) {
      CHECK(std::abs(d.b.col(j).sum() - 2.0) <= 2 * tol);
      ++checked;
    } else {
      CHECK(d.count_leak[j] > 0);
      CHECK(d.count_leak[j] == Approx(2.0 - d.b.col(j).sum()).margin(1e-15));
    }
    for (std::size_t i = j + 1; i < m.size(); ++i) CHECK(d.b(i, j) == 0.0);
  }
  CHECK(checked > 0);
}
const nlohmann::json kRate = powerLaw(1.0, 1.0);
}  // namespace

TEST_CASE("fixed pivot conserves count and length on uniform and geometric grids", "[pbm][discretisation]") {
  const std::vector<nlohmann::json> forms = {
      {{"form", "uniform_binary"}, {"min_fragment", 1.0}},
      {{"form", "gaussian"}, {"mean", 0.5}, {"sd", 0.11}, {"min_fragment", 1.0}},
      {{"form", "gaussian"}, {"mean", 0.3}, {"sd", 0.2}, {"min_fragment", 1.0}},
      {{"form", "fraction_table"}, {"edges", {0.0, 0.2, 0.4, 0.5, 0.6, 0.8, 1.0}}, {"density", {1, 2, 5, 5, 2, 1}},
       {"min_fragment", 1.0}},
  };
  const std::vector<SizeGrid> grids = {
      SizeGrid::uniform(SizeVariable::AspectRatio, 0.5, 30.5, 30),
      SizeGrid::uniform(SizeVariable::AspectRatio, 0.9, 20.9, 1000),
      SizeGrid::geometric(SizeVariable::AspectRatio, 0.9, 40.0, 60),
  };
  for (const auto& f : forms)
    for (const auto& g : grids) {
      INFO(f.dump() << " on " << g.size() << " classes");
      checkSums(makeModel(kernelsJson(kRate, f, "aspect_ratio"), g));
    }
}

TEST_CASE("fragments below the smallest pivot: the rule says what is kept", "[pbm][discretisation]") {
  const SizeGrid g = SizeGrid::uniform(SizeVariable::Length, 1.0, 11.0, 10);  // pivots 1.5 .. 10.5
  const auto k = kernelsJson(kRate, uniformBinary());
  const BreakageModel keep_length = makeModel(k, g, {}, BelowGrid::KeepLength);
  const BreakageModel keep_count = makeModel(k, g, {}, BelowGrid::KeepCount);
  for (std::size_t j = 0; j < 10; ++j) {
    const double x = g.pivots[j], x0 = g.pivots[0];
    // Uniform binary: 2 x0 / x fragments below x0, carrying length x0² / x.
    CHECK(keep_length.daughters().below_grid[j] == Approx(2 * x0 / x).epsilon(1e-13));
    CHECK(keep_length.daughters().count_leak[j] == Approx(2 * x0 / x - x0 / x).epsilon(1e-12));
    CHECK(std::abs(keep_length.daughters().length_leak[j]) < 1e-13);
    CHECK(std::abs(keep_count.daughters().count_leak[j]) < 1e-13);
    CHECK(keep_count.daughters().length_leak[j] == Approx((2 * x0 / x * x0 - x0 * x0 / x) / x).epsilon(1e-12));
  }
}

TEST_CASE("a b_ij table that does not conserve is refused, naming the class", "[pbm][discretisation]") {
  const SizeGrid g = SizeGrid::uniform(SizeVariable::AspectRatio, 0.5, 3.5, 3);  // pivots 1, 2, 3
  // Class 2 (AR 3) -> one daughter at AR 1 and one at AR 2: conserves. Class 1 -> two AR 1: conserves.
  nlohmann::json good = {{"form", "table"}, {"pivots", {1, 2, 3}}, {"b", {{0, 2, 1}, {0, 0, 1}, {0, 0, 0}}}};
  const BreakageModel m = makeModel(kernelsJson(kRate, good, "aspect_ratio"), g);
  CHECK_FALSE(m.daughters().breakable[0]);
  CHECK(m.daughters().b(0, 0) == 1.0);
  nlohmann::json bad = good;
  bad["b"] = {{0, 2, 2}, {0, 0, 0}, {0, 0, 0}};  // class 2: count 2 but length 2 != 3
  try {
    makeModel(kernelsJson(kRate, bad, "aspect_ratio"), g);
    FAIL("accepted a non-conserving table");
  } catch (const InputError& e) {
    const std::string what = e.what();
    CHECK_THAT(what, Catch::Contains("parent class 2"));
    CHECK_THAT(what, Catch::Contains("/daughters"));
  }
  nlohmann::json upward = good;
  upward["b"] = {{0, 2, 1}, {1, 0, 1}, {0, 0, 0}};
  CHECK_THROWS_WITH(makeModel(kernelsJson(kRate, upward, "aspect_ratio"), g),
                    Catch::Contains("/daughters/b/1/0") && Catch::Contains("larger than its parent"));
}
