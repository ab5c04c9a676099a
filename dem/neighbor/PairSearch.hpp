// The pairs of capsules within a skin of each other (capsule distance below the skin), found on a
// grid of bins: the search of a neighbour-list build (NeighborList::build).
#pragma once
#include <cstdint>
#include <vector>

#include "dem/particles/Particles.hpp"

namespace needle::dem {

struct PairsWithinSkin {
  std::vector<std::uint32_t> first, second;  // first < second, ordered by (first, second)
  std::size_t apart = 0;                     // of them, those whose capsules do not touch
};

// The pairs whose cores come within R_i + R_j + skin; the particles' positions must be finite
// (ComputationError otherwise, naming a particle that is not). On the OpenMP threads where
// runParallel says so; the result does not depend on their number.
PairsWithinSkin pairsWithinSkin(const Particles& p, double skin);

}  // namespace needle::dem
