// The fixed-pivot discretisation of Kumar & Ramkrishna (1996): a fragment of size v between
// pivots x_i <= v <= x_{i+1} is shared between them so that both count and length are kept.
#pragma once
#include "pbm/daughters/DaughterLaw.hpp"
#include "pbm/discretisation/BreakageMatrix.hpp"

namespace needle::pbm {

BreakageMatrix fixedPivotMatrix(const SizeGrid& grid, const DaughterLaw& law, BelowGrid rule);

}  // namespace needle::pbm
