// The DEM engine: particles, neighbour list, walls and the named effects, advanced by velocity
// Verlet (translation) and a quaternion update from the angular momentum of the axisymmetric
// body (rotation), as LIGGGHTS' nve/sphere does for spheres: half kick, drift, forces at the
// half-step velocities, half kick.
#pragma once
#include <algorithm>
#include <chrono>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "common/hdf5/H5File.hpp"
#include "dem/checkpoint/Archive.hpp"
#include "dem/contact/PairForces.hpp"
#include "dem/neighbor/AdaptiveSkin.hpp"
#include "dem/neighbor/NeighborList.hpp"
#include "dem/particles/Particles.hpp"
#include "dem/scene/Scene.hpp"
#include "dem/sim/BodyForces.hpp"
#include "dem/sim/Effect.hpp"
#include "dem/walls/Wall.hpp"

namespace needle::dem {

struct Timings {
  // effects: the effects' step hooks (breakage).
  double pair = 0, neighbor = 0, walls = 0, integrate = 0, body = 0, effects = 0, output = 0;
  double total() const { return pair + neighbor + walls + integrate + body + effects + output; }
};

class SpinBarrier;

class Simulation {
 public:
  // Inserts or reads the particles, builds the walls, the body forces and the effects `make`
  // builds (none without it), and computes the first forces.
  explicit Simulation(const Scene& scene, const EffectMaker& make = {});

  const Scene& scene() const { return scene_; }
  Particles& particles() { return p_; }
  const Particles& particles() const { return p_; }
  NeighborList& neighbors() { return nl_; }
  const NeighborList& neighbors() const { return nl_; }
  // How far from a wall the particles it notes at a neighbour build lie (NearParticles): the
  // skin, or with an adaptive skin its largest, so that a moving wall keeps its list as long as
  // with that skin, whatever the particles' skin is now.
  const std::optional<AdaptiveSkin>& adaptiveSkin() const { return adaptive_skin_; }
  double wallReach() const { return adaptive_skin_ ? std::max(adaptive_skin_->most, nl_.skin()) : nl_.skin(); }
  std::vector<std::unique_ptr<Wall>>& walls() { return walls_; }
  Wall* wall(const std::string& name);
  Wall* wallWithRole(const std::string& role);
  const MaterialTable& materials() const { return scene_.materials; }
  const PairKernel& kernel() const { return kernel_; }
  // Whether the next force computations record each contact (the pair kernel's sums by plane
  // segment and the wall contacts), for an effect that reads them (breakage sets it per step).
  void recordContacts(bool on) {
    kernel_.record = on;
    record_walls_ = on;
  }
  bool recordingContacts() const { return kernel_.record; }
  // Each particle's plane segments, by which the pair kernel sums the contacts it records (an
  // effect keeps them, one per particle).
  void setPlaneSegments(const AlignedVector<PlaneSegments>* segments) { kernel_.segments = segments; }
  ContactFlags flags() const { return {kernel_.friction, kernel_.damping}; }

  double dt() const { return dt_; }
  double rayleighTime() const { return rayleigh_; }
  double time() const { return time_; }
  long step() const { return step_; }
  void setTime(double t, long step) { time_ = t; step_ = step; }
  std::vector<std::unique_ptr<Effect>>& effects() { return effects_; }
  const std::vector<std::unique_ptr<Effect>>& effects() const { return effects_; }
  void addEffect(std::unique_ptr<Effect> e) { effects_.push_back(std::move(e)); }

  // (Re)computes the forces at the current state, as at the start of a run.
  void computeForces();
  void advance();  // one time step
  // Steps while more() returns true: advance(), then more(), again and again. On several
  // threads the team steps run in one parallel region with the calls of more() between them,
  // which run on one thread (a parallel region inside is a region of one thread): more() may
  // read the state and finish the step (finishStep), but not compute forces or add or remove
  // particles. For a driver that acts between steps (Runner).
  void advanceWhile(const std::function<bool()>& more);
  // With `on`, advance() leaves a step's closing half kick to the next step, which does it
  // together with its own first half in one pass over the particles (closeAndOpenStep: the same
  // bits); until finishStep() the velocities, angular momenta and angular velocities are those
  // of the half step. For a driver that reads the state only between some steps (Runner), which
  // calls finishStep() before each read. Off by default.
  void deferClosingKick(bool on) {
    finishStep();
    defer_closing_ = on;
  }
  // The closing half kick of the last step, if it is still to do.
  void finishStep();
  bool stepFinished() const { return !closing_due_; }

  // Of the finished step (a logic error while its closing kick is due).
  double kineticEnergy() const;
  std::size_t pairContacts() const { return pair_contacts_; }
  std::size_t wallContacts() const { return wall_contacts_; }
  const Timings& timings() const { return timings_; }
  Timings& timings() { return timings_; }
  std::vector<std::string> builtEffects() const;
  // How many times this process renumbered the particles in space (sortParticles).
  long long sorts() const { return sorts_; }

  // After particles are added or removed outside the step (breakage): resize wall histories
  // and force a neighbour rebuild.
  void particlesChanged();
  // After rods split outside the step (breakage; the walls' histories split already): the
  // neighbour list takes the daughters without a new search (NeighborList::split).
  void particlesSplit(const std::vector<NeighborList::Split>& splits);
  // Wall contacts reported during the last force computation (only while recordContacts is on).
  const std::vector<WallContact>& wallContactRecord() const { return wall_record_; }

 private:
  // One of VelocityVerlet's passes over every particle, on the threads' ranges. A step's
  // `opening` pass then, chunk by chunk while the chunk is in cache, checks the moves for the
  // neighbour list (NeighborList::movedHalfSkin) and starts the step's forces (startForces), in
  // the same parallel region: it returns whether the list needs a rebuild.
  using Halves = void (*)(Particles&, std::size_t, std::size_t, double);
  bool integrate(Halves halves, bool opening = false);
  // That pass over particles first … last − 1, on the calling thread; with `check`, whether one
  // of them has moved half a skin (the rest are then not checked).
  bool integrateRange(Halves halves, bool opening, bool check, double dt, std::size_t first, std::size_t last);
  // The forces of particles first … last − 1 cleared, then the body forces added.
  void startForces(std::size_t first, std::size_t last);
  // The forces at the current state, with the neighbour list rebuilt first where `rebuild`,
  // and the body forces added first unless the opening pass did (`body_forces_done`).
  void computeForces(bool rebuild, bool body_forces_done);
  // And tells the walls. moved: a rebuild because a segment end moved half a skin (the
  // adaptive skin changes only then); the particles are renumbered in space first where due.
  void buildNeighbors(bool moved);
  // Whether a rebuild for movement now renumbers the particles: the first after each multiple
  // of the scene's sort_every steps (by default kSortEvery, from kSortMinParticles particles
  // on). Decided from the step and the list alone, so a restart and any number of threads
  // renumber at the same steps.
  bool sortDue() const;
  // Renumbers the particles in space (spatialOrder) and everything kept per particle with them:
  // the neighbour list's pairs and histories, the walls' histories, the effects' state.
  void sortParticles();
  // Several threads: the step in one parallel region (the team step), where each stage of
  // advance() had its own, when no effect acts and no contacts are recorded, the closing kick is
  // deferred and the list was built for these particles (teamReady). False, having done
  // nothing, if not. In parts: openTeamStep before the stages (one thread), teamStages on
  // every thread of the region, closeTeamStep after (one thread; the forces of a step that
  // needs a rebuild, outside the region).
  struct TeamStep;
  bool advanceAsTeam();
  bool teamReady() const;
  bool effectActing() const;
  void openTeamStep(TeamStep& s);
  void teamStages(TeamStep& s, SpinBarrier& barrier, int t, int team);
  void closeTeamStep(TeamStep& s);
  // LAMMPS sorts every 1000 steps by default (atom_modify sort); below some ten thousand
  // particles every particle's lines fit in the cache anyway, and small beds keep the order
  // they were made in.
  static constexpr long kSortEvery = 1000;
  static constexpr std::size_t kSortMinParticles = 10000;
  Scene scene_;
  Particles p_;
  NeighborList nl_;
  std::optional<AdaptiveSkin> adaptive_skin_;  // none: the skin stays as the scene or the default set it
  PairKernel kernel_;
  std::vector<std::unique_ptr<Wall>> walls_;
  std::vector<std::unique_ptr<BodyForce>> body_;
  std::vector<std::unique_ptr<Effect>> effects_;
  double dt_ = 0, rayleigh_ = 0, time_ = 0;
  long step_ = 0;
  std::size_t pair_contacts_ = 0, wall_contacts_ = 0;
  bool record_walls_ = false;
  bool defer_closing_ = false, closing_due_ = false;
  std::vector<WallContact> wall_record_;
  Timings timings_;
  long long sorts_ = 0;
};

// Rayleigh time step π R √(ρ/G)/(0.1631 ν + 0.8766), the smallest over the particles.
double rayleighTimeStep(const Particles& p, const MaterialTable& mt);

}  // namespace needle::dem
