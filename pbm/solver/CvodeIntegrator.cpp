// See CvodeIntegrator.hpp. Every SUNDIALS return value is checked, as the SUNDIALS examples do.
#include "pbm/solver/CvodeIntegrator.hpp"

#include <cvode/cvode.h>
#include <cvode/cvode_proj.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include <chrono>
#include <cmath>

#include "common/errors/InputError.hpp"
#include "pbm/solver/SerialVectorOps.hpp"
#include "pbm/solver/TriangularLinearSolver.hpp"

namespace needle::pbm {

namespace {

// What the C callbacks see through CVODE's user-data pointer.
struct Session {
  const BreakageModel* model = nullptr;
  std::vector<double> S;                   // rates at the Jacobian's time
  std::vector<sunindextype> colptr, rows;  // CSC pattern of J (KLU only)
  std::string last_error;
  // Length projection: w = pivots, L0 = w·N(0), ewt = scratch vector.
  N_Vector ewt = nullptr;
  const double* w = nullptr;
  double L0 = 0;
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

// After each step, the projection onto w·N = L0 that changes each class by the least relative
// amount: c_i = −r w_i m_i / Σ_j w_j² m_j with r = w·N − L0 and m_i = max(N_i, 0)². Empty or
// clipped classes (N_i <= 0) are not touched, so the projection never undoes positivity, and
// |c_i / N_i| <= |r| / L0-ish, round-off-sized. CVODE's projection interface (cvode_proj.h);
// the error estimate is projected onto the tangent space with the same weights.
extern "C" int projectLength(sunrealtype, N_Vector ycur, N_Vector corr, sunrealtype, N_Vector err, void* user) {
  auto* s = static_cast<Session*>(user);
  const sunindextype n = N_VGetLength(ycur);
  const double* y = N_VGetArrayPointer(ycur);
  double* m = N_VGetArrayPointer(s->ewt);  // scratch for the weights
  double* c = N_VGetArrayPointer(corr);
  double r = -s->L0, q = 0;
  for (sunindextype i = 0; i < n; ++i) {
    r += s->w[i] * y[i];
    m[i] = y[i] > 0 ? y[i] * y[i] : 0.0;
    q += s->w[i] * s->w[i] * m[i];
  }
  if (!(q > 0)) return -1;  // nothing left to carry the length: cannot happen for N(0) != 0
  for (sunindextype i = 0; i < n; ++i) c[i] = -r * s->w[i] * m[i] / q;
  if (err) {
    double* er = N_VGetArrayPointer(err);
    double re = 0;
    for (sunindextype i = 0; i < n; ++i) re += s->w[i] * er[i];
    for (sunindextype i = 0; i < n; ++i) er[i] -= re * s->w[i] * m[i] / q;
  }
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
  const double atol = o.atol > 0 ? o.atol : 1e-12 * std::max(total, 1e-300);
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
    N_Vector ewt = nullptr;
    ~Free() {
      if (ewt) N_VDestroy(ewt);
      if (cvode) CVodeFree(&cvode);
      if (LS) SUNLinSolFree(LS);
      if (A) SUNMatDestroy(A);
      if (constraints) N_VDestroy(constraints);
      if (y) N_VDestroy(y);
    }
  } f;
  f.y = checkNew(N_VNew_Serial(static_cast<sunindextype>(n), ctx), "a vector");
  // Fused vector operations: CVODE updates the Nordsieck history in one pass instead of q.
  check(N_VEnableFusedOps_Serial(f.y, SUNTRUE), "N_VEnableFusedOps_Serial", session);
  // ... with the operations compiled here; every vector below is a clone of y and has them.
  useCompiledSerialOps(f.y);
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
    f.constraints = checkNew(N_VClone(f.y), "a vector");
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

  // Project onto constant total length only where the discretisation itself keeps it (the
  // keep_count rule creates length below the grid on purpose).
  double worst_leak = 0;
  for (double l : model.daughters().length_leak) worst_leak = std::max(worst_leak, std::abs(l));
  const bool project = o.conserve_length && worst_leak <= 1e-12;
  if (project) {
    f.ewt = checkNew(N_VClone(f.y), "a vector");
    session.ewt = f.ewt;
    session.w = model.grid().pivots.data();
    for (std::size_t i = 0; i < n; ++i) session.L0 += model.grid().pivots[i] * N0[i];
    check(CVodeSetProjFn(f.cvode, projectLength), "CVodeSetProjFn", session);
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
  s.length_projection = project;
  if (project) check(CVodeGetNumProjEvals(f.cvode, &s.projections), "CVodeGetNumProjEvals", session);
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
