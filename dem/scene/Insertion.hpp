// Particles for a scene: generated in a region without overlap (random positions and
// orientations, aspect ratios mono, Gaussian or listed), or read from CSV.
#pragma once
#include <random>

#include <memory>
#include <vector>

#include "dem/particles/Particles.hpp"
#include "dem/scene/Scene.hpp"
#include "dem/walls/Wall.hpp"

namespace needle::dem {

// Adds every group's particles to p (ids from 1), generated ones where neither another particle
// nor any of `walls` (a shaft, blades) is touched. Throws InputError when a region cannot hold
// its particles or a CSV file is malformed (naming the file and line). CSV states are taken as given.
void insertParticles(const Scene& scene, Particles& p, std::mt19937_64& rng, const std::vector<std::unique_ptr<Wall>>& walls);

}  // namespace needle::dem
