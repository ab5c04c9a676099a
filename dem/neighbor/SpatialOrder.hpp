// An order of the particles that follows space, for renumbering them at a neighbour build
// (Simulation::buildNeighbors), as LAMMPS' atom_modify sort does: the particles of a pair then
// lie near each other in index, so the pair kernel's loads stay in cache and a thread's range of
// particles (ThreadRanges) shares few pairs with another's (PairOwners' late pairs).
#pragma once
#include <cstdint>
#include <vector>

#include "dem/particles/Particles.hpp"

namespace needle::dem {

// order[k]: the particle to put at index k. Bins of width `bin` (m, > 0) over the particles'
// centres, visited row by row with the bed's longest extent slowest, so that equal ranges of
// index are slabs across it; within a bin, particles keep their present order. It depends on
// the positions alone (not on the number of threads), so runs stay bit-identical for any.
std::vector<std::uint32_t> spatialOrder(const Particles& p, double bin);

}  // namespace needle::dem
