// Particles for a scene: generated in a region without overlap (random positions and
// orientations, aspect ratios mono, Gaussian or listed), or read from CSV.
#pragma once
#include <random>

#include "dem/particles/Particles.hpp"
#include "dem/scene/Scene.hpp"

namespace needle::dem {

// Adds every group's particles to p (ids from 1). Throws InputError when a region cannot hold
// its particles or a CSV file is malformed (naming the file and line).
void insertParticles(const Scene& scene, Particles& p, std::mt19937_64& rng);

}  // namespace needle::dem
