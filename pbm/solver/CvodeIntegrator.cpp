// See CvodeIntegrator.hpp. Every SUNDIALS return value is checked, as the SUNDIALS examples do.
#include "pbm/solver/CvodeIntegrator.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include <chrono>
#include <cmath>

#include "common/errors/InputError.hpp"
#include "pbm/solver/TriangularLinearSolver.hpp"

namespace needle::pbm {

namespace {

// What the C callbacks see through CVODE's user-data pointer.
struct Session {
  const BreakageModel* model = nullptr;
  std::vector<double> S;                   // rates at the Jacobian's time
  std::vector<sunindextype> colptr, rows;  // CSC pattern of J (KLU only)
  std::string last_error;
};

void check(int flag, const char* call, const Session& s) {
  if (flag < 0) {
    std::string msg = std::string("CVODE: ") + call + " failed: " + CVodeGetReturnFlagName(flag);
    if (!s.last_error.empty()) msg += " (" + s.last_error + ")";
    throw ComputationError(msg);
  }
}

template <class P>
P* checkNew(P* p, const char* what) {
  if (!p) throw ComputationError(std::string("SUNDIALS: cannot create ") + what);
  return p;
}

extern "C" void errorHandler(int, const char* module, const char* function, char* msg, void* user) {
  static_cast<Session*>(user)->last_error = std::string(module) + "/" + function + ": " + msg;
}

extern "C" int rhsFn(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
  const auto* s = static_cast<Session*>(user);
  s->model->rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
  return 0;
}

extern "C" int denseJacFn(sunrealtype t, N_Vector, N_Vector, SUNMatrix J, void* user, N_Vector, N_Vector, N_Vector) {
  auto* s = static_cast<Session*>(user);
  s->model->rates(t, s->S);
  const std::size_t n = s->model->size();
  for (std::size_t j = 0; j < n; ++j) {
    sunrealtype* col = SM_COLUMN_D(J, j);
    for (std::size_t i = 0; i <= j; ++i) col[i] = s->model->jacobian(i, j, s->S);
    for (std::size_t i = j + 1; i < n; ++i) col[i] = 0.0;
  }
  return 0;
}

// CSC pattern: column j holds rows i <= j where b_ij != 0, and always the diagonal.
std::vector<sunindextype> sparsityColumns(const BreakageMatrix& d, std::vector<sunindextype>& rows) {
  const std::size_t n = d.size();
  std::vector<sunindextype> colptr(n + 1, 0);
  rows.clear();
  for (std::size_t j = 0; j < n; ++j) {
    for (std::size_t i = 0; i <= j; ++i)
      if (i == j || d.b(i, j) != 0.0) rows.push_back(static_cast<sunindextype>(i));
    colptr[j + 1] = static_cast<sunindextype>(rows.size());
  }
  return colptr;
}

extern "C" int sparseJacFn(sunrealtype t, N_Vector, N_Vector, SUNMatrix J, void* user, N_Vector, N_Vector, N_Vector) {
  auto* s = static_cast<Session*>(user);
  s->model->rates(t, s->S);
  sunindextype* cp = SUNSparseMatrix_IndexPointers(J);
  sunindextype* rv = SUNSparseMatrix_IndexValues(J);
  sunrealtype* v = SUNSparseMatrix_Data(J);
  std::copy(s->colptr.begin(), s->colptr.end(), cp);
  std::copy(s->rows.begin(), s->rows.end(), rv);
  const std::size_t n = s->model->size();
  for (std::size_t j = 0; j < n; ++j)
    for (sunindextype k = s->colptr[j]; k < s->colptr[j + 1]; ++k)
      v[k] = s->model->jacobian(static_cast<std::size_t>(s->rows[k]), j, s->S);
  return 0;
}

}  // namespace

Trajectory integrate(const BreakageModel& model, std::span<const double> N0, std::span<const double> times,
                     const SolverOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  const std::size_t n = model.size();
  if (N0.size() != n) throw ComputationError("integrate: initial state has the wrong size");
  for (std::size_t k = 0; k < times.size(); ++k)
    if (times[k] < 0 || (k > 0 && !(times[k] > times[k - 1])))
      throw ComputationError("integrate: output times must be >= 0 and increase strictly");
  double total = 0;
  for (double v : N0) total += v;
  const double atol = o.atol > 0 ? o.atol : 1e-15 * std::max(total, 1e-300);
  const std::string solver = o.linear_solver == "auto" ? "triangular" : o.linear_solver;

  Session session;
  session.model = &model;
  session.S.assign(n, 0.0);
  if (solver == "klu") session.colptr = sparsityColumns(model.daughters(), session.rows);

  struct Context {
    SUNContext ctx = nullptr;
    ~Context() {
      if (ctx) SUNContext_Free(&ctx);
    }
  } context;
  if (SUNContext_Create(nullptr, &context.ctx) != 0) throw ComputationError("SUNDIALS: cannot create a context");
  SUNContext ctx = context.ctx;
  // Freed in reverse order of creation, before the context.
  struct Free {
    void* cvode = nullptr;
    N_Vector y = nullptr, constraints = nullptr;
    SUNMatrix A = nullptr;
    SUNLinearSolver LS = nullptr;
    ~Free() {
      if (cvode) CVodeFree(&cvode);
      if (LS) SUNLinSolFree(LS);
      if (A) SUNMatDestroy(A);
      if (constraints) N_VDestroy(constraints);
      if (y) N_VDestroy(y);
    }
  } f;
  f.y = checkNew(N_VNew_Serial(static_cast<sunindextype>(n), ctx), "a vector");
  std::copy(N0.begin(), N0.end(), N_VGetArrayPointer(f.y));
  f.cvode = checkNew(CVodeCreate(CV_BDF, ctx), "the CVODE solver");
  check(CVodeSetErrHandlerFn(f.cvode, errorHandler, &session), "CVodeSetErrHandlerFn", session);
  check(CVodeInit(f.cvode, rhsFn, 0.0, f.y), "CVodeInit", session);
  check(CVodeSetUserData(f.cvode, &session), "CVodeSetUserData", session);
  check(CVodeSStolerances(f.cvode, o.rtol, atol), "CVodeSStolerances", session);
  check(CVodeSetMaxNumSteps(f.cvode, o.max_steps), "CVodeSetMaxNumSteps", session);
  check(CVodeSetMaxOrd(f.cvode, o.max_order), "CVodeSetMaxOrd", session);
  if (o.initial_step > 0) check(CVodeSetInitStep(f.cvode, o.initial_step), "CVodeSetInitStep", session);
  if (o.positivity) {
    f.constraints = checkNew(N_VNew_Serial(static_cast<sunindextype>(n), ctx), "a vector");
    N_VConst(1.0, f.constraints);  // 1.0: N_i >= 0
    check(CVodeSetConstraints(f.cvode, f.constraints), "CVodeSetConstraints", session);
  }
  if (solver == "triangular") {
    f.LS = checkNew(makeTriangularNewtonSolver(ctx, f.cvode, model), "the triangular linear solver");
    check(CVodeSetLinearSolver(f.cvode, f.LS, nullptr), "CVodeSetLinearSolver", session);
  } else if (solver == "dense") {
    f.A = checkNew(SUNDenseMatrix(static_cast<sunindextype>(n), static_cast<sunindextype>(n), ctx), "a dense matrix");
    f.LS = checkNew(SUNLinSol_Dense(f.y, f.A, ctx), "the dense linear solver");
    check(CVodeSetLinearSolver(f.cvode, f.LS, f.A), "CVodeSetLinearSolver", session);
    check(CVodeSetJacFn(f.cvode, denseJacFn), "CVodeSetJacFn", session);
  } else {
    f.A = checkNew(SUNSparseMatrix(static_cast<sunindextype>(n), static_cast<sunindextype>(n),
                                   static_cast<sunindextype>(session.rows.size()), CSC_MAT, ctx),
                   "a sparse matrix");
    f.LS = checkNew(SUNLinSol_KLU(f.y, f.A, ctx), "the KLU linear solver");
    check(CVodeSetLinearSolver(f.cvode, f.LS, f.A), "CVodeSetLinearSolver", session);
    check(CVodeSetJacFn(f.cvode, sparseJacFn), "CVodeSetJacFn", session);
  }

  Trajectory out;
  out.time.assign(times.begin(), times.end());
  out.N.resize(static_cast<Eigen::Index>(times.size()), static_cast<Eigen::Index>(n));
  double t = 0;
  for (std::size_t k = 0; k < times.size(); ++k) {
    if (times[k] > t) {
      check(CVodeSetStopTime(f.cvode, times[k]), "CVodeSetStopTime", session);
      sunrealtype tret = t;
      check(CVode(f.cvode, times[k], f.y, &tret, CV_NORMAL), "CVode", session);
      t = tret;
    }
    const double* y = N_VGetArrayPointer(f.y);
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(y[i]))
        throw ComputationError("CVODE: N of class " + std::to_string(i) + " is not finite at t = " +
                               std::to_string(times[k]) + " s");
      out.N(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(i)) = y[i];
    }
  }

  SolverStats& s = out.stats;
  s.linear_solver = solver;
  s.atol = atol;
  check(CVodeGetNumSteps(f.cvode, &s.steps), "CVodeGetNumSteps", session);
  check(CVodeGetNumRhsEvals(f.cvode, &s.rhs_evals), "CVodeGetNumRhsEvals", session);
  check(CVodeGetNumLinSolvSetups(f.cvode, &s.lin_setups), "CVodeGetNumLinSolvSetups", session);
  check(CVodeGetNumErrTestFails(f.cvode, &s.error_test_fails), "CVodeGetNumErrTestFails", session);
  check(CVodeGetNumNonlinSolvIters(f.cvode, &s.nonlinear_iters), "CVodeGetNumNonlinSolvIters", session);
  check(CVodeGetNumNonlinSolvConvFails(f.cvode, &s.nonlinear_conv_fails), "CVodeGetNumNonlinSolvConvFails", session);
  check(CVodeGetNumJacEvals(f.cvode, &s.jac_evals), "CVodeGetNumJacEvals", session);
  check(CVodeGetNumLinRhsEvals(f.cvode, &s.rhs_evals_jac), "CVodeGetNumLinRhsEvals", session);
  if (s.steps > 0) {
    check(CVodeGetLastOrder(f.cvode, &s.last_order), "CVodeGetLastOrder", session);
    check(CVodeGetLastStep(f.cvode, &s.last_step), "CVodeGetLastStep", session);
    check(CVodeGetActualInitStep(f.cvode, &s.first_step), "CVodeGetActualInitStep", session);
  }
  s.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace needle::pbm
