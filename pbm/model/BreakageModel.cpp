// See BreakageModel.hpp.
#include "pbm/model/BreakageModel.hpp"

namespace needle::pbm {

BreakageModel::BreakageModel(SizeGrid grid, Kernels kernels, WorkRate work)
    : grid_(std::move(grid)),
      kernels_(std::move(kernels)),
      work_(work),
      net_(kernels_.daughters.b - Eigen::MatrixXd::Identity(grid_.size(), grid_.size())),
      per_unit_(kernels_.rate->per() == RateLaw::Per::Work ? work.dWdt() : 1.0),
      S_(grid_.size()),
      z_(grid_.size()) {}

void BreakageModel::rates(double t, std::span<double> S) const {
  kernels_.rate->evaluate(work(t), S);
  if (per_unit_ != 1.0)
    for (double& s : S) s *= per_unit_;
}

void BreakageModel::rhs(double t, const double* N, double* dNdt) const {
  rates(t, std::span<double>(S_.data(), S_.size()));
  const Eigen::Map<const Eigen::VectorXd> n(N, static_cast<Eigen::Index>(size()));
  z_ = S_.cwiseProduct(n);  // breaks per second in each class
  Eigen::Map<Eigen::VectorXd>(dNdt, static_cast<Eigen::Index>(size())).noalias() = net_.triangularView<Eigen::Upper>() * z_;
}

}  // namespace needle::pbm
