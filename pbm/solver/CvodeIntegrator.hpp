// Integrates a BreakageModel with SUNDIALS CVODE: BDF, Newton, the analytic triangular
// Jacobian; the Newton systems are solved by back-substitution (TriangularLinearSolver) by
// default, or by SUNDIALS' dense LU or KLU (sparse) for comparison; N >= 0 kept by
// constraints, and stop times at the outputs so that no output is interpolated.
#pragma once
#include <Eigen/Dense>

#include <span>
#include <string>
#include <vector>

#include "pbm/model/BreakageModel.hpp"

namespace needle::pbm {

struct SolverOptions {
  double rtol = 1e-8;
  // Absolute tolerance on N; < 0: 1e-12 x the initial total number. CVODE keeps N >= 0 by
  // zeroing components that undershoot by less than the local tolerance, which adds length;
  // the length projection below takes it out again (drift ~1e-15 instead of up to 1e-10).
  double atol = -1;
  std::string linear_solver = "auto";  // "auto" (= "triangular") | "triangular" | "dense" | "klu"
  long max_steps = 500000;           // per output interval
  int max_order = 5;
  double initial_step = 0;           // 0: CVODE's estimate
  bool positivity = true;            // CVodeSetConstraints(N >= 0)
  // Project each step onto constant total length (CVodeSetProjFn) when the discretisation
  // conserves length; removes the length CVODE's positivity correction adds.
  bool conserve_length = true;
};

struct SolverStats {
  std::string linear_solver;
  bool length_projection = false;
  long projections = 0;
  long steps = 0, rhs_evals = 0, jac_evals = 0, lin_setups = 0, error_test_fails = 0;
  long nonlinear_iters = 0, nonlinear_conv_fails = 0, rhs_evals_jac = 0;
  int last_order = 0;
  double atol = 0, last_step = 0, first_step = 0, wall_seconds = 0;
};

struct Trajectory {
  std::vector<double> time;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> N;  // time x class
  SolverStats stats;
};

// `times` must increase and start at or after 0 (the initial state is at t = 0).
Trajectory integrate(const BreakageModel& model, std::span<const double> N0, std::span<const double> times,
                     const SolverOptions& options);

}  // namespace needle::pbm
