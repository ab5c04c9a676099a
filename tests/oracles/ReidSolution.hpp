// Exact solution of the linear discrete breakage system dN/dt = A N with A upper triangular
// and distinct diagonal entries −λ_i among coupled classes (Reid 1965): N_i(t) = Σ_{j>=i} a_ij e^{−λ_j t}, the
// coefficients from a back recursion. Long double throughout. Independent of CVODE.
#pragma once
#include <vector>

namespace needle::oracles {

class ReidSolution {
 public:
  // A: n x n row-major, upper triangular (A_ij = b_ij S_j − δ_ij S_j); N0: initial state.
  ReidSolution(const std::vector<double>& A_row_major, const std::vector<double>& N0);
  std::vector<double> at(double t) const;
  double smallestRateGap() const { return gap_; }  // min |λ_i − λ_j| / max λ over coupled pairs

 private:
  std::size_t n_;
  std::vector<long double> lambda_;
  std::vector<std::vector<long double>> a_;  // a_[i][j], j >= i
  double gap_ = 0;
};

}  // namespace needle::oracles
