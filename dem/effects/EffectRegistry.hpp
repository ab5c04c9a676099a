// The step effects a scene can name (dem/sim/Effect.hpp), one registry row each, as LAMMPS
// registers its styles: a name and how to build it. Body forces have their own registry
// (dem/sim/BodyForces.cpp), friction and contact damping are switches of the contact law.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "dem/scene/Scene.hpp"
#include "dem/sim/Effect.hpp"
#include "dem/sim/WorkClock.hpp"

namespace needle::dem {

// The effects the scene names, in registry order, for `sim` (during its construction: its
// particles are there, its forces not yet). `work` outlives them.
std::vector<std::unique_ptr<Effect>> makeEffects(const Scene& scene, Simulation& sim, const WorkClock& work);
// An EffectMaker for Simulation's constructor.
EffectMaker sceneEffects(const WorkClock& work);
// The names the registry knows.
std::vector<std::string> registeredEffects();

}  // namespace needle::dem
