// When particle loops run on several threads. A parallel region costs microseconds to start,
// so a loop pays only when its work is well above that: the pair kernel, the neighbour search,
// breakage and mesh walls from a thousand particles, the light per-particle loops
// (integration, zeroing, body forces, analytic walls) from 4,096 (on 2 threads, 2,000 settled
// spheres ran slower with every loop parallel, 8,000 faster: bench/results/HISTORY.md).
// Results do not depend on either.
#pragma once
#include <omp.h>

#include <cstddef>

namespace needle::dem {

inline constexpr std::size_t kParallelMinParticles = 1000;
// Sphere pairs cost a few nanoseconds each (the batched kernel): below this many spheres a
// second thread gains less than its start-up and the boundary pairs cost (a settled bed of
// 2,000 spheres ran slower on two threads than on one, also with the owner ranges of
// PairOwners: bench/results/HISTORY.md). These thresholds hold where a step's stages each take a
// region of their own (Simulation::advance); the team step (Simulation::advanceAsTeam, one
// region per step) runs every stage on every thread from kParallelMinParticles.
inline constexpr std::size_t kParallelMinSpheres = 4096;
inline constexpr std::size_t kParallelMinParticlesLight = 4096;
inline bool runParallel(std::size_t particles) { return particles >= kParallelMinParticles && omp_get_max_threads() > 1; }
inline bool runParallelLight(std::size_t particles) {
  return particles >= kParallelMinParticlesLight && omp_get_max_threads() > 1;
}

}  // namespace needle::dem
