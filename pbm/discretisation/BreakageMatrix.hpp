// b_ij on a grid: the expected number of daughters landing in class i per break of a parent
// in class j (upper triangular, i <= j), with what the discretisation could not keep.
#pragma once
#include <Eigen/Dense>

#include <string>
#include <vector>

#include "pbm/grid/SizeGrid.hpp"

namespace needle::pbm {

// What happens to a fragment smaller than the smallest pivot.
enum class BelowGrid {
  KeepLength,  // assigned to class 0 with weight v/x_0: length kept, count lost
  KeepCount,   // assigned to class 0 whole: count kept, length created
};
std::string toString(BelowGrid b);

struct BreakageMatrix {
  Eigen::MatrixXd b;                 // n x n, zero below the diagonal
  std::vector<bool> breakable;       // false: the class cannot split (b_jj = 1, no effect)
  std::vector<double> below_grid;    // per parent class: fragments per break smaller than x_0
  std::vector<double> count_leak;    // per parent: 2 − Σ_i b_ij for a breakable class
  std::vector<double> length_leak;   // per parent: (Σ_i x_i b_ij − x_j) / x_j
  BelowGrid rule = BelowGrid::KeepLength;
  std::string source;                // "fixed_pivot" or "table"

  std::size_t size() const { return static_cast<std::size_t>(b.rows()); }
};

// Throws ComputationError naming the first breakable class whose fragments all lie in the grid
// but whose b_ij miss Σ_i b_ij = 2 or Σ_i x_i b_ij = x_j by more than tolerance (relative).
void checkConservation(const BreakageMatrix& m, const SizeGrid& grid, double tolerance = 1e-12);

}  // namespace needle::pbm
