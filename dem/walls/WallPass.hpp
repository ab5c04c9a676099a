// Every wall's contacts in one parallel region, not one region per wall: a region costs a few
// microseconds, about what a plane's contacts with a settled bed's near particles cost.
#pragma once
#include <memory>
#include <vector>

#include "dem/walls/Wall.hpp"

namespace needle::dem {

// Applies the walls in order (Wall::begin, block, end): the same forces, reactions and records,
// bit for bit, as one wall after another. Returns the number of contacts; appends the contacts
// to `record` where given.
std::size_t applyWalls(const std::vector<std::unique_ptr<Wall>>& walls, Particles& p, const MaterialTable& mt,
                       ContactFlags flags, double dt, std::vector<WallContact>* record);

}  // namespace needle::dem
