// When the particle loops run on several threads: not below a couple of thousand particles,
// where OpenMP's fork and join cost more than the loop. Results do not depend on it.
#pragma once
#include <omp.h>

#include <cstddef>

namespace needle::dem {

inline constexpr std::size_t kParallelMinParticles = 1000;
inline bool runParallel(std::size_t particles) { return particles >= kParallelMinParticles && omp_get_max_threads() > 1; }

}  // namespace needle::dem
