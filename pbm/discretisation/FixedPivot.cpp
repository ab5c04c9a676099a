// See FixedPivot.hpp. For parent class j and each pivot interval [x_i, x_{i+1}] below x_j,
// the fragments there (count C, moment about x_i M) go (C − M/h) to class i and M/h to i+1
// (h = x_{i+1} − x_i): Σ shares = C and Σ x·shares = x_i C + M = ∫ v β dv, Kumar & Ramkrishna
// (1996) Eq. 17 for two properties (number and length).
#include "pbm/discretisation/FixedPivot.hpp"

#include <cmath>
#include <sstream>

#include "common/errors/InputError.hpp"

namespace needle::pbm {

std::string toString(BelowGrid b) { return b == BelowGrid::KeepLength ? "keep_length" : "keep_count"; }

BreakageMatrix fixedPivotMatrix(const SizeGrid& grid, const DaughterLaw& law, BelowGrid rule) {
  const std::size_t n = grid.size();
  const auto& x = grid.pivots;
  BreakageMatrix m;
  m.b = Eigen::MatrixXd::Zero(n, n);
  m.breakable.assign(n, true);
  m.below_grid.assign(n, 0.0);
  m.count_leak.assign(n, 0.0);
  m.length_leak.assign(n, 0.0);
  m.rule = rule;
  m.source = "fixed_pivot";
  for (std::size_t j = 0; j < n; ++j) {
    if (!law.canBreak(x[j])) {
      m.breakable[j] = false;
      m.b(j, j) = 1.0;  // a "break" returns the parent unchanged: no effect on N
      continue;
    }
    for (std::size_t i = 0; i < j; ++i) {
      const double h = x[i + 1] - x[i];
      const auto s = law.fragments(x[j], x[i], x[i + 1]);
      const double upper = s.moment_about_a / h;
      m.b(i, j) += s.count - upper;
      m.b(i + 1, j) += upper;
    }
    // Fragments below the smallest pivot.
    const auto below = law.fragments(x[j], 0.0, x[0]);
    m.below_grid[j] = below.count;
    if (below.count > 0) {
      if (rule == BelowGrid::KeepLength) m.b(0, j) += below.moment_about_a / x[0];
      else m.b(0, j) += below.count;
    }
    double count = 0, length = 0;
    for (std::size_t i = 0; i <= j; ++i) {
      count += m.b(i, j);
      length += x[i] * m.b(i, j);
    }
    m.count_leak[j] = 2.0 - count;
    m.length_leak[j] = (length - x[j]) / x[j];
  }
  checkConservation(m, grid);
  return m;
}

void checkConservation(const BreakageMatrix& m, const SizeGrid& grid, double tolerance) {
  for (std::size_t j = 0; j < m.size(); ++j) {
    if (!m.breakable[j] || m.below_grid[j] > 0) continue;
    const bool count_ok = std::abs(m.count_leak[j]) <= tolerance * 2.0;
    const bool length_ok = std::abs(m.length_leak[j]) <= tolerance;
    if (!count_ok || !length_ok) {
      std::ostringstream os;
      os.precision(17);
      os << "daughter distribution (" << m.source << ") fails conservation for parent class " << j
         << " (pivot " << grid.pivots[j] << "): sum_i b_ij = " << 2.0 - m.count_leak[j]
         << " (must be 2), sum_i x_i b_ij / x_j = " << 1.0 + m.length_leak[j] << " (must be 1), tolerance "
         << tolerance;
      throw ComputationError(os.str());
    }
  }
}

}  // namespace needle::pbm
