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

// applyWalls in its three parts, for a caller that holds a parallel region for the whole step
// (Simulation's team step): begin on one thread; the blocks on every thread of the region (an
// orphaned worksharing loop per wall, static, without waits: the same blocks per thread in every
// wall); end on one thread, after the region.
void beginWalls(const std::vector<std::unique_ptr<Wall>>& walls, Particles& p, const MaterialTable& mt, ContactFlags flags,
                double dt, bool record);
void wallBlocks(const std::vector<std::unique_ptr<Wall>>& walls, std::size_t particles);
std::size_t endWalls(const std::vector<std::unique_ptr<Wall>>& walls, std::vector<WallContact>* record);

}  // namespace needle::dem
