// See ReidSolution.hpp. Substituting N_i = Σ_j a_ij e^{−λ_j t} into
// dN_i/dt = −λ_i N_i + Σ_{k>i} A_ik N_k gives, for j > i,
//   a_ij (λ_i − λ_j) = Σ_{k=i+1}^{j} A_ik a_kj,   and a_ii = N_i(0) − Σ_{j>i} a_ij.
#include "oracles/ReidSolution.hpp"

#include <cmath>
#include <stdexcept>

namespace needle::oracles {

ReidSolution::ReidSolution(const std::vector<double>& A, const std::vector<double>& N0)
    : n_(N0.size()), lambda_(n_), a_(n_, std::vector<long double>(n_, 0.0L)) {
  if (A.size() != n_ * n_) throw std::invalid_argument("ReidSolution: A must be n x n");
  long double maxl = 0;
  for (std::size_t i = 0; i < n_; ++i) {
    lambda_[i] = -static_cast<long double>(A[i * n_ + i]);
    maxl = std::max(maxl, std::fabs(lambda_[i]));
  }
  long double gap = INFINITY;
  for (std::size_t ii = n_; ii-- > 0;) {
    long double sum = 0;
    for (std::size_t j = ii + 1; j < n_; ++j) {
      long double s = 0;
      for (std::size_t k = ii + 1; k <= j; ++k) s += static_cast<long double>(A[ii * n_ + k]) * a_[k][j];
      // A mode that does not reach class ii (s = 0, e.g. from a class that cannot break and so
      // has λ = 0 like ii) contributes nothing; equal rates with s != 0 would need t e^{−λt}.
      if (s == 0) continue;
      if (lambda_[ii] == lambda_[j]) throw std::invalid_argument("ReidSolution: coupled classes with equal rates");
      gap = std::min(gap, std::fabs(lambda_[ii] - lambda_[j]));
      a_[ii][j] = s / (lambda_[ii] - lambda_[j]);
      sum += a_[ii][j];
    }
    a_[ii][ii] = static_cast<long double>(N0[ii]) - sum;
  }
  gap_ = static_cast<double>(gap / maxl);
}

std::vector<double> ReidSolution::at(double t) const {
  std::vector<double> N(n_);
  for (std::size_t i = 0; i < n_; ++i) {
    long double s = 0;
    for (std::size_t j = i; j < n_; ++j) s += a_[i][j] * std::exp(-lambda_[j] * static_cast<long double>(t));
    N[i] = static_cast<double>(s);
  }
  return N;
}

}  // namespace needle::oracles
