// A matrix-embedded SUNDIALS linear solver for the Newton systems (I − γJ) x = b of a breakage
// PBM. J = (B − I) diag(S(t)) is upper triangular (a daughter is never larger than its parent),
// so each solve is one back-substitution at the current γ and t, O(n²/2), with no matrix to
// form, copy or factor: dense LU costs O(n³/3) per setup plus O(n²) copies.
#pragma once
#include <sundials/sundials_linearsolver.h>

#include "pbm/model/BreakageModel.hpp"

namespace needle::pbm {

// cvode_mem: the CVODE instance the solver serves (it reads γ and t from it at each solve).
// Attach with CVodeSetLinearSolver(cvode_mem, LS, nullptr).
SUNLinearSolver makeTriangularNewtonSolver(SUNContext ctx, void* cvode_mem, const BreakageModel& model);

}  // namespace needle::pbm
