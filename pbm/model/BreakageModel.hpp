// The discrete population balance (paper Eq. 5, with the parent-class share b_jj kept):
//   dN_i/dt = −S_i(t) N_i + Σ_{j>=i} b_ij S_j(t) N_j,
// its right-hand side and its analytic Jacobian J_ij = (b_ij − δ_ij) S_j (upper triangular).
#pragma once
#include <Eigen/Dense>

#include <span>
#include <vector>

#include "pbm/kernels/Kernels.hpp"
#include "pbm/model/WorkRate.hpp"

namespace needle::pbm {

class BreakageModel {
 public:
  BreakageModel(SizeGrid grid, Kernels kernels, WorkRate work);

  std::size_t size() const { return grid_.size(); }
  const SizeGrid& grid() const { return grid_; }
  const BreakageMatrix& daughters() const { return kernels_.daughters; }
  const RateLaw& rateLaw() const { return *kernels_.rate; }
  const WorkRate& workRate() const { return work_; }
  double work(double t) const { return work_.work(t); }

  void rates(double t, std::span<double> S) const;               // 1/s at time t
  void rhs(double t, const double* N, double* dNdt) const;
  // Column j of J at time t: (b_ij − δ_ij) S_j for i <= j; S must come from rates(t).
  double jacobian(std::size_t i, std::size_t j, std::span<const double> S) const { return net_(i, j) * S[j]; }
  const Eigen::MatrixXd& net() const { return net_; }  // b_ij − δ_ij

 private:
  SizeGrid grid_;
  Kernels kernels_;
  WorkRate work_;
  // b_ij − δ_ij, formed once: the loss term then never cancels against the parent-class gain
  // in floating point (for a class that cannot break it is exactly 0, not S_j N_j − S_j N_j).
  Eigen::MatrixXd net_;
  double per_unit_;                     // dW/dt for a per-work law, 1 for a per-time law
  mutable Eigen::VectorXd S_, z_;       // scratch for rhs()
};

}  // namespace needle::pbm
