// The two halves of a velocity Verlet step for a range of particles, translation and the rigid
// body's rotation, in loops the compiler vectorises (compiled with the batched loops' options).
#pragma once
#include <cstddef>

#include "dem/particles/Particles.hpp"

namespace needle::dem {

// Kick by half a step (v += h F/m, L += h τ), drift by dt, ω at the half step; rods then turn by
// dt ω (rotateBy, exact exponential map) and take ω = I⁻¹ L in the turned frame.
void firstHalfStep(Particles& p, std::size_t first, std::size_t last, double dt);

// The closing kick by half a step and ω = I⁻¹ L.
void secondHalfStep(Particles& p, std::size_t first, std::size_t last, double dt);

// The second half of one step and the first half of the next, a chunk of particles at a time:
// the same operations per particle as the two calls above one after the other (each particle's
// update is its own), with a chunk's columns still in cache for the second.
void closeAndOpenStep(Particles& p, std::size_t first, std::size_t last, double dt);

}  // namespace needle::dem
