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
#include "dem/walls/Wall.hpp"

namespace needle::dem {

struct Timings {
  double pair = 0, neighbor = 0, walls = 0, integrate = 0, body = 0, breakage = 0, output = 0;
  double total() const { return pair + neighbor + walls + integrate + body + breakage + output; }
  // Whole steps while breakage is on, counted and timed by whether they tested for breaks
  // (breakage.test_every). Compared within one run, whose host drift slows both kinds alike,
  // their mean wall times say what the tests add to a step (BreakSteps::added).
  struct BreakSteps {
    long tested = 0, untested = 0;
    double tested_time = 0, untested_time = 0;  // s
    bool bothRan() const { return tested > 0 && untested > 0; }
    // The mean step over the mean untested step, less 1 (NaN unless both kinds ran).
    double added() const {
      if (!bothRan()) return std::numeric_limits<double>::quiet_NaN();
      const double all = (tested_time + untested_time) / static_cast<double>(tested + untested);
      return all / (untested_time / static_cast<double>(untested)) - 1;
    }
  } break_steps;
};

// Extra work an effect does inside a step (breakage): called after the forces; it may record
// outputs of its own, sampled at the histogram interval and written into dem.h5, and keeps its
// state in checkpoints.
class StepHook {
 public:
  virtual ~StepHook() = default;
  virtual const char* name() const = 0;
  virtual void afterForces(class Simulation& sim) = 0;
  virtual void sample(class Simulation&) {}
  virtual void write(const h5::Group&) const {}
  virtual void save(ArchiveWriter&) const {}
  // From a checkpoint, after the simulation's particles (so a hook can rebuild what it keeps per particle).
  virtual void load(ArchiveReader&, const class Simulation&) {}
};

class SpinBarrier;

class Simulation {
 public:
  explicit Simulation(const Scene& scene);  // inserts or reads the particles, builds walls and effects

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
  void recordContacts(bool on) {
    kernel_.record = on;
    record_walls_ = on;
  }
  // Each particle's plane segments, by which the pair kernel sums the contacts it records
  // (breakage keeps them, one per particle).
  void setPlaneSegments(const AlignedVector<PlaneSegments>* segments) { kernel_.segments = segments; }
  ContactFlags flags() const { return {kernel_.friction, kernel_.damping}; }

  double dt() const { return dt_; }
  double rayleighTime() const { return rayleigh_; }
  double time() const { return time_; }
  long step() const { return step_; }
  void setTime(double t, long step) { time_ = t; step_ = step; }
  // Dimensionless work W = ∫ ω σ_lid/σ_Y dt since breakage was enabled (paper Eq. 11, ω in rad/s).
  double work() const { return work_; }
  void setWork(double w) { work_ = w; }
  std::vector<std::unique_ptr<StepHook>>& hooks() { return hooks_; }
  // Whether the current phase lets particles break (the runner sets it per phase).
  bool breakageOn() const { return breakage_on_; }
  void setBreakageOn(bool on) {
    breakage_on_ = on;
    recordContacts(on);
  }
  // With breakage on, the contacts are recorded (and breakage tests) on every k-th step only
  // (steps whose number is a multiple of k; 1: every step).
  void setBreakTestEvery(long k) { break_test_every_ = k; }
  long breakTestEvery() const { return break_test_every_; }
  // Whether this step's force computation records the contacts for a break test (set by each
  // step from its number; on from setBreakageOn(true) until the next step).
  bool breakTestStep() const { return kernel_.record; }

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

  void addHook(std::unique_ptr<StepHook> hook) { hooks_.push_back(std::move(hook)); }
  // After particles are added or removed outside the step (breakage): resize wall histories
  // and force a neighbour rebuild.
  void particlesChanged();
  // Wall contacts reported during the last force computation (only while a hook asks for them).
  void recordWallContacts(bool on) { record_walls_ = on; }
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
  // adaptive skin changes only then).
  void buildNeighbors(bool moved);
  // Several threads: the step in one parallel region (the team step), where each stage of
  // advance() had its own, when no breakage records contacts this step, the closing kick is
  // deferred and the list was built for these particles (teamReady). False, having done
  // nothing, if not. In parts: openTeamStep before the stages (one thread), teamStages on
  // every thread of the region, closeTeamStep after (one thread; the forces of a step that
  // needs a rebuild, outside the region).
  struct TeamStep;
  bool advanceAsTeam();
  bool teamReady() const;
  void openTeamStep(TeamStep& s);
  void teamStages(TeamStep& s, SpinBarrier& barrier, int t, int team);
  void closeTeamStep(TeamStep& s);
  Scene scene_;
  Particles p_;
  NeighborList nl_;
  std::optional<AdaptiveSkin> adaptive_skin_;  // none: the skin stays as the scene or the default set it
  PairKernel kernel_;
  std::vector<std::unique_ptr<Wall>> walls_;
  std::vector<std::unique_ptr<BodyForce>> body_;
  std::vector<std::unique_ptr<StepHook>> hooks_;
  double dt_ = 0, rayleigh_ = 0, time_ = 0, work_ = 0;
  long step_ = 0, break_test_every_ = 1;
  std::size_t pair_contacts_ = 0, wall_contacts_ = 0;
  bool record_walls_ = false, breakage_on_ = false;
  bool defer_closing_ = false, closing_due_ = false;
  std::vector<WallContact> wall_record_;
  Timings timings_;
};

// Rayleigh time step π R √(ρ/G)/(0.1631 ν + 0.8766), the smallest over the particles.
double rayleighTimeStep(const Particles& p, const MaterialTable& mt);

}  // namespace needle::dem
