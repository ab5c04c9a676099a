// The daughter forms a kernels file can name (`/daughters/form`), one registry row each:
// uniform_binary, gaussian, fraction_table (fraction laws, discretised by fixed pivot) and
// table (b_ij given on the run's grid, checked for conservation).
#pragma once
#include <memory>

#include "common/json/JsonInput.hpp"
#include "pbm/daughters/DaughterLaw.hpp"
#include "pbm/discretisation/BreakageMatrix.hpp"

namespace needle::pbm {

BreakageMatrix makeBreakageMatrix(const JsonInput& daughters, const SizeGrid& grid, BelowGrid rule);

// The continuous law behind a fraction form (not for "table"); used by oracles and extraction.
DaughterLaw makeDaughterLaw(const JsonInput& daughters);

}  // namespace needle::pbm
