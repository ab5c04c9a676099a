// What an effect a scene names may do inside a step (breakage is one): the hooks the simulation
// calls, each a no-op unless the effect overrides it. Effects are built by name from the
// registry (dem/effects/EffectRegistry.cpp), one row each; a scene that does not name one never
// builds it. docs/design.md, "Adding an effect", walks through a new one.
#pragma once
#include <functional>
#include <memory>
#include <vector>

#include "common/hdf5/H5File.hpp"
#include "dem/checkpoint/Archive.hpp"
#include "dem/scene/Scene.hpp"

namespace needle::dem {

class Simulation;

class Effect {
 public:
  virtual ~Effect() = default;
  virtual const char* name() const = 0;

  // Whether it adds particles that touch others when they appear (breakage's daughters): the
  // neighbour list then keeps each pair's overlap at birth. Asked once, as the list is made.
  virtual bool addsParticles() const { return false; }
  // At the start of each of the scene's phases, and at a restart inside one (the phase's keys
  // say whether the effect acts in it).
  virtual void enterPhase(Simulation&, const PhaseSpec&) {}
  // Whether it acts on the steps now: the simulation then runs every step stage by stage and
  // calls beforeForces, afterForces and stepTimed (no team step, Simulation::advanceWhile).
  virtual bool acting() const { return false; }

  // Each step, after the clock has advanced and before the forces (e.g. whether this step's
  // forces record their contacts: Simulation::recordContacts).
  virtual void beforeForces(Simulation&) {}
  // Each step, after the forces (it may add forces, or add and remove particles). Not called by
  // the forces a simulation computes before its first step (Simulation::computeForces()).
  virtual void afterForces(Simulation&) {}
  // The wall time of a whole step it acted on, s.
  virtual void stepTimed(const Simulation&, double /*seconds*/) {}

  // The particles were renumbered at a neighbour build (Particles::permute; order[i]: the old
  // index of particle i), before the forces of the step: what it keeps per particle must follow.
  virtual void particlesReordered(Simulation&, const std::vector<std::uint32_t>& /*order*/) {}

  // Its records: sampled at the histogram interval, written into dem.h5 at the end.
  virtual void sample(Simulation&) {}
  virtual void write(const h5::Group& /*root*/) const {}
  // Its own counters in dem.h5's /timings and in the end-of-run log.
  virtual void writeTimings(const h5::Group& /*timings*/) const {}
  virtual void logTimings() const {}

  // Its state in checkpoints. load() runs after the simulation's particles are loaded (so an
  // effect can rebuild what it keeps per particle).
  virtual void save(ArchiveWriter&) const {}
  virtual void load(ArchiveReader&, const Simulation&) {}
};

// Builds the effects the scene names for the simulation they join (the registry's
// makeEffects, bound to what the effects read besides the simulation).
using EffectMaker = std::function<std::vector<std::unique_ptr<Effect>>(const Scene&, Simulation&)>;

}  // namespace needle::dem
