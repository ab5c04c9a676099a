// Per-particle body forces a scene can name (registry rows in BodyForces.cpp): gravity and a
// background viscous drag for settling. Built only when named; each is one loop per step over each
// thread's range, in the pass that clears the forces (Simulation::startForces).
#pragma once
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "dem/particles/Particles.hpp"
#include "dem/scene/Scene.hpp"

namespace needle::dem {

class BodyForce {
 public:
  virtual ~BodyForce() = default;
  virtual const char* name() const = 0;
  // Adds the force (and torque) to particles first … last − 1.
  virtual void apply(Particles& p, std::size_t first, std::size_t last) const = 0;
};

// The body forces the scene names, in registry order.
std::vector<std::unique_ptr<BodyForce>> makeBodyForces(const Scene& scene);

}  // namespace needle::dem
