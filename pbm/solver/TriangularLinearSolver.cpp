// See TriangularLinearSolver.hpp; built on SUNLinSolNewEmpty as the SUNDIALS manual describes
// for user-supplied linear solvers, in the SUNLINEARSOLVER_MATRIX_EMBEDDED form that CVODE
// calls with no SUNMatrix (the ARKODE matrix-embedded example does the same).
#include "pbm/solver/TriangularLinearSolver.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>

#include <Eigen/Dense>
#include <vector>

namespace needle::pbm {

namespace {

struct Content {
  void* cvode_mem;
  const BreakageModel* model;
  std::vector<double> S;
};

SUNLinearSolver_Type getType(SUNLinearSolver) { return SUNLINEARSOLVER_MATRIX_EMBEDDED; }
SUNLinearSolver_ID getId(SUNLinearSolver) { return SUNLINEARSOLVER_CUSTOM; }

// Column sweep: x_j = r_j / (1 − γ J_jj), then r_i += γ J_ij x_j for i < j, with
// J_ij = (b_ij − δ_ij) S_j read from the model's net matrix (column-major, contiguous in i).
int solve(SUNLinearSolver LS, SUNMatrix, N_Vector x, N_Vector b, sunrealtype) {
  auto* c = static_cast<Content*>(LS->content);
  sunrealtype tcur = 0, gamma = 0, rl1 = 0;
  N_Vector ypred = nullptr, yn = nullptr, fn = nullptr, zn1 = nullptr;
  void* user = nullptr;
  if (CVodeGetNonlinearSystemData(c->cvode_mem, &tcur, &ypred, &yn, &fn, &gamma, &rl1, &zn1, &user) != CV_SUCCESS)
    return SUNLS_MEM_FAIL;
  c->model->rates(tcur, c->S);
  const Eigen::MatrixXd& net = c->model->net();
  const Eigen::Index n = net.rows();
  Eigen::Map<Eigen::VectorXd> r(N_VGetArrayPointer(x), n);
  r = Eigen::Map<const Eigen::VectorXd>(N_VGetArrayPointer(b), n);
  for (Eigen::Index j = n - 1; j >= 0; --j) {
    const double gs = gamma * c->S[j];
    r[j] /= 1.0 - gs * net(j, j);  // net_jj = b_jj − 1 <= 0: the pivot is >= 1
    if (j > 0) r.head(j) += (gs * r[j]) * net.col(j).head(j);
  }
  return SUNLS_SUCCESS;
}

int freeSolver(SUNLinearSolver LS) {
  delete static_cast<Content*>(LS->content);
  LS->content = nullptr;
  SUNLinSolFreeEmpty(LS);
  return SUNLS_SUCCESS;
}

}  // namespace

SUNLinearSolver makeTriangularNewtonSolver(SUNContext ctx, void* cvode_mem, const BreakageModel& model) {
  SUNLinearSolver LS = SUNLinSolNewEmpty(ctx);
  if (!LS) return nullptr;
  LS->content = new Content{cvode_mem, &model, std::vector<double>(model.size())};
  LS->ops->gettype = getType;
  LS->ops->getid = getId;
  LS->ops->solve = solve;
  LS->ops->free = freeSolver;
  return LS;
}

}  // namespace needle::pbm
