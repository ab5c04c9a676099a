// Helpers shared by the PBM tests: kernels built in memory and a model on a given grid.
#pragma once
#include <nlohmann/json.hpp>

#include <numeric>

#include "pbm/run/PbmRun.hpp"

namespace needle::pbm::test {

inline nlohmann::json kernelsJson(nlohmann::json rate, nlohmann::json daughters, const char* variable = "length") {
  return {{"schema", kKernelsSchema}, {"size_variable", variable}, {"rate", std::move(rate)}, {"daughters", std::move(daughters)}};
}

inline nlohmann::json uniformBinary() { return {{"form", "uniform_binary"}}; }
inline nlohmann::json powerLaw(double k, double lambda) {
  return {{"form", "power_law_size"}, {"per", "time"}, {"k", k}, {"lambda", lambda}};
}

inline BreakageModel makeModel(const nlohmann::json& kernels, const SizeGrid& grid, WorkRate work = {},
                               BelowGrid rule = BelowGrid::KeepLength) {
  const KernelsFile kf = KernelsFile::fromJson(kernels, "test-kernels.json");
  return BreakageModel(grid, buildKernels(kf, grid, rule), work);
}

inline double total(const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0); }

template <class Row>
double lengthOf(const Row& N, const SizeGrid& g) {
  double s = 0;
  for (std::size_t i = 0; i < g.size(); ++i) s += N[i] * g.pivots[i];
  return s;
}

// The solver's dense Jacobian-free view of A = (B − I) diag(S) at time t, row-major.
inline std::vector<double> systemMatrix(const BreakageModel& m, double t) {
  const std::size_t n = m.size();
  std::vector<double> S(n), A(n * n, 0.0);
  m.rates(t, S);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i; j < n; ++j) A[i * n + j] = m.jacobian(i, j, S);
  return A;
}

inline double orderOf(double coarse_error, double fine_error) { return std::log2(std::abs(coarse_error / fine_error)); }

}  // namespace needle::pbm::test
