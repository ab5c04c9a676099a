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

// Back-substitution by columns, from the largest class down (net = B − I, column-major):
//   x_j = r_j / (1 − γ net_jj S_j),  then  r_i += γ net_ij S_j x_j  for i < j,
// each update a contiguous axpy.
int solve(SUNLinearSolver LS, SUNMatrix, N_Vector x, N_Vector b, sunrealtype) {
  auto* c = static_cast<Content*>(LS->content);
  sunrealtype tcur = 0, gamma = 0, rl1 = 0;
  N_Vector ypred = nullptr, yn = nullptr, fn = nullptr, zn1 = nullptr;
  void* user = nullptr;
  if (CVodeGetNonlinearSystemData(c->cvode_mem, &tcur, &ypred, &yn, &fn, &gamma, &rl1, &zn1, &user) != CV_SUCCESS)
    return SUNLS_MEM_FAIL;
  c->model->rates(tcur, c->S);
  const Eigen::MatrixXd& net = c->model->net();
  const std::size_t n = static_cast<std::size_t>(net.rows());
  double* r = N_VGetArrayPointer(x);
  const double* bv = N_VGetArrayPointer(b);
  std::copy(bv, bv + n, r);
  for (std::size_t j = n; j-- > 0;) {
    const double* col = net.data() + j * n;
    const double gs = gamma * c->S[j];
    r[j] /= 1.0 - gs * col[j];  // net_jj = b_jj − 1 <= 0: the pivot is >= 1
    const double a = gs * r[j];
    if (a == 0.0) continue;
    for (std::size_t i = 0; i < j; ++i) r[i] += a * col[i];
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
