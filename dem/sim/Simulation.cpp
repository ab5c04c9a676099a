// See Simulation.hpp.
#include "dem/parallel/Parallel.hpp"
#include "dem/sim/Simulation.hpp"
#include "dem/neighbor/SpatialOrder.hpp"

#include <spdlog/spdlog.h>

#include <atomic>
#include <exception>
#include <omp.h>
#include <numbers>
#include <stdexcept>

#include "common/errors/InputError.hpp"
#include "dem/scene/Insertion.hpp"
#include "dem/scene/RunEstimate.hpp"
#include "dem/parallel/SpinBarrier.hpp"
#include "dem/sim/VelocityVerlet.hpp"
#include "dem/walls/MeshWall.hpp"
#include "dem/walls/PrimitiveWalls.hpp"
#include "dem/walls/WallPass.hpp"

namespace needle::dem {

namespace {
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::unique_ptr<Wall> makeWall(const WallSpec& w) {
  if (w.type == "plane") return std::make_unique<PlaneWall>(w.name, w.material_index, w.point, w.normal);
  if (w.type == "cylinder")
    return std::make_unique<CylinderWall>(w.name, w.material_index, w.axis_point, w.axis, w.radius, w.inside);
  std::vector<Triangle> tris = readStl(w.stl);
  for (Triangle& t : tris)
    for (Vec3& v : t) v = w.scale * v + w.offset;
  return std::make_unique<MeshWall>(w.name, w.material_index, std::move(tris), w.axis_point, w.axis);
}

}  // namespace

double rayleighTimeStep(const Particles& p, const MaterialTable& mt) {
  double dt = INFINITY;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Material& m = mt.materials[p.material[i]];
    dt = std::min(dt, std::numbers::pi * p.radius[i] * std::sqrt(m.density / m.shearModulus()) / (0.1631 * m.poisson + 0.8766));
  }
  return dt;
}

Simulation::Simulation(const Scene& scene, const EffectMaker& make) : scene_(scene), nl_(1.0, 1) {
  checkMemory(scene_);
  std::mt19937_64 rng(scene_.seed);
  for (const WallSpec& w : scene_.walls) walls_.push_back(makeWall(w));
  insertParticles(scene_, p_, rng, walls_);
  if (p_.size() == 0) throw InputError(scene_.path.string() + ": /particles: no particles");
  if (make) effects_ = make(scene_, *this);
  const bool spheres = p_.allSpheres();
  double dmin = INFINITY;
  for (double r : p_.radius) dmin = std::min(dmin, 2 * r);
  // Default skins: 0.1 d for spheres (LIGGGHTS' usual choice, the shared bench); for capsules
  // adaptive (AdaptiveSkin) between 0.1 d and 0.5 d, from 0.5 d: their spinning ends would force
  // a rebuild every few steps with 0.1 d in an agitated bed, while a settled bed, which rarely
  // rebuilds, pays every step for the pairs a large skin lists (bench/results/dem-skin.md).
  if (scene_.adaptive_skin || (scene_.skin == 0 && !spheres)) adaptive_skin_ = AdaptiveSkin{0.1 * dmin, 0.5 * dmin};
  const double skin = scene_.skin > 0 ? scene_.skin : adaptive_skin_ ? adaptive_skin_->most : 0.1 * dmin;
  // Birth overlaps exist only where an effect adds particles (breakage's daughters; spheres
  // never break).
  const bool births = std::any_of(effects_.begin(), effects_.end(), [](const auto& e) { return e->addsParticles(); });
  nl_ = NeighborList(skin, spheres ? 1 : 3, !spheres && births);
  kernel_.spheres = spheres;
  kernel_.friction = scene_.has("friction");
  kernel_.damping = scene_.has("contact_damping");
  for (auto& w : walls_) w->resize(p_.size());
  body_ = makeBodyForces(scene_);
  rayleigh_ = rayleighTimeStep(p_, scene_.materials);
  dt_ = scene_.dt ? *scene_.dt : *scene_.dt_fraction * rayleigh_;
  if (scene_.dt && dt_ > Scene::kMaxRayleighFraction * rayleigh_ && !scene_.allow_large_dt)
    JsonInput(scene_.json, scene_.path.string(), "")
        .at("time_step")
        .at("value")
        .fail(fmt::format("{:.4g} s is {:.0f} % of the Rayleigh time {:.4g} s, above the 50 % allowed: contacts would be "
                          "resolved in too few steps (set \"allow_large\": true to run it anyway)",
                          dt_, 100 * dt_ / rayleigh_, rayleigh_));
  checkStepBudget(scene_, dt_);
  if (dt_ > 0.3 * rayleigh_)
    spdlog::warn("time step {:.4g} s is {:.0f} % of the Rayleigh time {:.4g} s: contacts may be resolved in too few steps "
                 "(20 % is usual)", dt_, 100 * dt_ / rayleigh_, rayleigh_);
  double vmax = 0;
  for (std::size_t i = 0; i < p_.size(); ++i) vmax = std::max(vmax, norm(p_.velocity(i)));
  if (vmax * dt_ > 0.5 * skin)
    spdlog::warn("neighbour skin {:.3g} m is less than twice the largest initial displacement per step ({:.3g} m)", skin,
                 vmax * dt_);
  computeForces();
}

Wall* Simulation::wall(const std::string& name) {
  for (auto& w : walls_)
    if (w->name() == name) return w.get();
  return nullptr;
}

Wall* Simulation::wallWithRole(const std::string& role) {
  for (std::size_t k = 0; k < walls_.size(); ++k)
    if (scene_.walls[k].role == role) return walls_[k].get();
  return nullptr;
}

std::vector<std::string> Simulation::builtEffects() const {
  std::vector<std::string> e;
  for (const auto& b : body_) e.push_back(b->name());
  if (kernel_.friction) e.push_back("friction");
  if (kernel_.damping) e.push_back("contact_damping");
  for (const auto& w : walls_) e.push_back("wall:" + w->name());
  for (const auto& x : effects_) e.push_back(x->name());
  return e;
}

void Simulation::particlesChanged() {
  for (auto& w : walls_) w->resize(p_.size());
  buildNeighbors(false);
}

void Simulation::particlesSplit(const std::vector<NeighborList::Split>& splits) {
  if (nl_.canSplit(p_, splits)) return nl_.split(p_, splits);
  particlesChanged();
}

void Simulation::buildNeighbors(bool moved) {
  // The skin adapts where the list is rebuilt because the particles moved half a skin (its
  // lifetime then says how fast they move), not where particles were added or removed.
  if (adaptive_skin_ && moved && nl_.builds() > 0)
    nl_.setSkin(adaptive_skin_->next(nl_.skin(), step_ - nl_.builtAt(), nl_.apartAtBuild(), p_.size()));
  if (moved && sortDue()) sortParticles();
  nl_.build(p_, step_);
  for (auto& w : walls_) w->neighborsRebuilt(p_, wallReach(), 0.5 * nl_.skin());
}

bool Simulation::sortDue() const {
  const long every = scene_.sort_every ? *scene_.sort_every : p_.size() >= kSortMinParticles ? kSortEvery : 0;
  return every > 0 && nl_.builds() > 0 && nl_.builtFor(p_) && step_ / every != nl_.builtAt() / every;
}

void Simulation::sortParticles() {
  // Bins of half the longest particle and the skin: about half the reach of a pair, as LAMMPS
  // bins by half the neighbour cutoff.
  double longest = 0;
  for (std::size_t i = 0; i < p_.size(); ++i) longest = std::max(longest, p_.length[i]);
  const std::vector<std::uint32_t> order = spatialOrder(p_, 0.5 * (longest + nl_.skin()));
  p_.permute(order);
  nl_.renumber(p_, order);
  for (auto& w : walls_) w->permute(order);
  for (auto& e : effects_) e->particlesReordered(*this, order);
  ++sorts_;
}

void Simulation::computeForces() {
  const auto t0 = Clock::now();
  const bool rebuild = nl_.needsRebuild(p_);
  timings_.neighbor += since(t0);
  computeForces(rebuild, false);
}

void Simulation::startForces(std::size_t first, std::size_t last) {
  for (std::size_t i = first; i < last; ++i) p_.fx[i] = p_.fy[i] = p_.fz[i] = p_.tx[i] = p_.ty[i] = p_.tz[i] = 0.0;
  for (const auto& b : body_) b->apply(p_, first, last);
}

void Simulation::computeForces(bool rebuild, bool body_forces_done) {
  auto t0 = Clock::now();
  if (rebuild) buildNeighbors(true);
  timings_.neighbor += since(t0);
  const std::size_t n = p_.size();
  t0 = Clock::now();
  if (!body_forces_done)
    forEachRange(p_.ranges, n, runParallelLight(n), [&](std::size_t first, std::size_t last) { startForces(first, last); });
  timings_.body += since(t0);
  t0 = Clock::now();
  pair_contacts_ = kernel_.apply(p_, nl_, scene_.materials, dt_);
  timings_.pair += since(t0);
  t0 = Clock::now();
  wall_record_.clear();
  wall_contacts_ = applyWalls(walls_, p_, scene_.materials, flags(), dt_, record_walls_ ? &wall_record_ : nullptr);
  if (kernel_.record)  // the sums by plane segment hold every contact
    for (const WallContact& c : wall_record_) kernel_.addContact(p_, c.particle, c.point, c.force);
  timings_.walls += since(t0);
}

bool Simulation::integrateRange(Halves halves, bool opening, bool check, double dt, std::size_t first, std::size_t last) {
  // In chunks, so that the opening pass's check and clearing read what was just written, from
  // the first-level cache (after a whole range, the check reads it all again from farther
  // away and costs as much as a pass of its own).
  constexpr std::size_t kChunk = 256;
  bool m = !check;  // once one has moved, the rest need not be checked
  for (std::size_t c0 = first; c0 < last; c0 += kChunk) {
    const std::size_t c1 = std::min(last, c0 + kChunk);
    halves(p_, c0, c1, dt);
    if (!opening) continue;
    if (!m) m = nl_.movedHalfSkin(p_, c0, c1);
    startForces(c0, c1);
  }
  return check && m;
}

bool Simulation::integrate(Halves halves, bool opening) {
  const std::size_t n = p_.size();
  const double dt = dt_;  // a local: the lambda must not read the member through `this` per range
  const bool check = opening && nl_.builtFor(p_);
  std::atomic<bool> moved{false};
  forEachRange(p_.ranges, n, runParallelLight(n), [&](std::size_t first, std::size_t last) {
    if (integrateRange(halves, opening, check, dt, first, last)) moved.store(true, std::memory_order_relaxed);
  });
  return opening && (!check || moved.load(std::memory_order_relaxed));
}

void Simulation::finishStep() {
  if (!closing_due_) return;
  const auto t0 = Clock::now();
  integrate(secondHalfStep);
  closing_due_ = false;
  timings_.integrate += since(t0);
}

// Why one region: a parallel region and a barrier each cost a few microseconds, a sizeable part
// of a small bed's step, so with a region for each of the opening pass, the lines, the pair
// kernel, its sums and the walls, a bed of a few thousand spheres gained little from a second
// thread (bench/results/HISTORY.md, "Two cores at 2,000 spheres"). Here the stages are divided
// by spinning barriers (SpinBarrier: libgomp's makes a system call at each) in one region: the
// opening pass and the packed lines (each thread its particles), the pair kernel (its pair
// range, which reads the others' lines), the pair sums (which add the others' late pairs), the
// walls (whose blocks cross the ranges). If the moves call for a rebuild, the forces are
// computed as in advance(), after the region.
struct Simulation::TeamStep {
  Clock::time_point start, opened, paired;
  bool zero = false;  // the pair sums are to be zeroed (PairKernel::teamPrepare)
  Halves halves = nullptr;
  std::atomic<bool> moved{false};
  std::atomic<std::size_t> touching{0}, unheld{0};
};

bool Simulation::teamReady() const {
  const int threads = omp_get_max_threads();
  // (Its barriers spin: not with more threads than cores. The cores counted once: each count is
  // a system call.)
  static const int cores = omp_get_num_procs();
  return threads >= 2 && threads <= cores && runParallel(p_.size()) && defer_closing_ && !effectActing() &&
         !kernel_.record && !record_walls_ && nl_.builtFor(p_);
}

bool Simulation::effectActing() const {
  return std::any_of(effects_.begin(), effects_.end(), [](const auto& e) { return e->acting(); });
}

void Simulation::openTeamStep(TeamStep& s) {
  s.start = Clock::now();
  // The walls move first: neither they nor the particles' half step read the other.
  for (auto& w : walls_) w->advance(dt_);
  s.zero = kernel_.teamPrepare(p_, nl_, scene_.materials);
  beginWalls(walls_, p_, scene_.materials, flags(), dt_, false);
  s.halves = closing_due_ ? closeAndOpenStep : firstHalfStep;
  s.moved.store(false, std::memory_order_relaxed);
  s.touching.store(0, std::memory_order_relaxed);
  s.unheld.store(0, std::memory_order_relaxed);
}

void Simulation::teamStages(TeamStep& s, SpinBarrier& barrier, int t, int team) {
  const std::size_t n = p_.size();
  const auto [first, last] = p_.ranges.of(t, team, n);
  if (integrateRange(s.halves, true, true, dt_, first, last)) s.moved.store(true, std::memory_order_relaxed);
  kernel_.teamPack(p_, first, last, s.zero);
  barrier.wait(team);
  if (t == 0) s.opened = Clock::now();
  if (s.moved.load(std::memory_order_relaxed)) return;  // the forces after the region, with a rebuild
  std::size_t u = 0;
  s.touching.fetch_add(kernel_.teamPairs(p_, nl_, dt_, t, u), std::memory_order_relaxed);
  s.unheld.fetch_add(u, std::memory_order_relaxed);
  barrier.wait(team);
  kernel_.teamSums(p_, nl_, first, last);
  barrier.wait(team);
  if (t == 0) s.paired = Clock::now();
  wallBlocks(walls_, n);
}

void Simulation::closeTeamStep(TeamStep& s) {
  closing_due_ = false;
  time_ += dt_;  // the forces belong to the new time
  ++step_;
  timings_.integrate += std::chrono::duration<double>(s.opened - s.start).count();
  if (s.moved) {
    computeForces(true, true);
  } else {
    kernel_.teamFinish(s.unheld);
    pair_contacts_ = s.touching;
    wall_record_.clear();
    wall_contacts_ = endWalls(walls_, nullptr);
    timings_.pair += std::chrono::duration<double>(s.paired - s.opened).count();
    timings_.walls += since(s.paired);
  }
  const auto t1 = Clock::now();
  for (auto& e : effects_) e->afterForces(*this);
  timings_.effects += since(t1);
  closing_due_ = true;  // (done with the next step's first half)
}

bool Simulation::advanceAsTeam() {
  if (!teamReady()) return false;
  advanceWhile([] { return false; });  // one team step
  return true;
}

// Team steps one after another in one region, with `more` and the steps' serial parts on thread
// 0 between them while the others wait at a barrier: each region's start and end cost a system
// call (libgomp's futex_wake) besides the region's own start-up.
void Simulation::advanceWhile(const std::function<bool()>& more) {
  for (;;) {
    if (!teamReady()) {
      advance();
      if (!more()) return;
      continue;
    }
    const int threads = omp_get_max_threads();
    TeamStep s;
    openTeamStep(s);
    SpinBarrier barrier;
    std::atomic<bool> short_team{false};
    bool leave = false, stop = false;  // thread 0's, between two barriers
    std::exception_ptr error;          // from thread 0's part (nothing may leave the region by throwing)
#pragma omp parallel num_threads(threads)
    {
      const int t = omp_get_thread_num(), team = omp_get_num_threads();
      if (team != threads) short_team.store(true);
      while (team == threads) {
        teamStages(s, barrier, t, team);
        barrier.wait(team);
        if (t == 0) {
          if (s.moved) {
            leave = true;  // the step ends after the region, with a rebuild
          } else {
            try {
              closeTeamStep(s);
              if (!more()) leave = stop = true;
              else if (!teamReady()) leave = true;
              else openTeamStep(s);
            } catch (...) {
              error = std::current_exception();
              leave = stop = true;
            }
          }
        }
        barrier.wait(team);
        if (leave) break;
      }
    }
    if (short_team) throw std::logic_error("the team step got fewer threads than it divided the work for");
    if (error) std::rethrow_exception(error);
    if (stop) return;
    if (s.moved) {
      closeTeamStep(s);
      if (!more()) return;
    }
  }
}

void Simulation::advance() {
  if (advanceAsTeam()) return;
  auto t0 = Clock::now();
  const auto step_start = t0;
  // The last step's closing kick, if it is due, and this step's first half, in one pass, which
  // also checks the moves for the neighbour list and starts the forces with the body forces
  // (their time counts as integration).
  const bool rebuild = integrate(closing_due_ ? closeAndOpenStep : firstHalfStep, true);
  closing_due_ = false;
  for (auto& w : walls_) w->advance(dt_);
  time_ += dt_;  // the forces below belong to the new time
  ++step_;
  for (auto& e : effects_) e->beforeForces(*this);
  timings_.integrate += since(t0);
  computeForces(rebuild, true);
  t0 = Clock::now();
  for (auto& e : effects_) e->afterForces(*this);
  timings_.effects += since(t0);
  if (defer_closing_) {
    closing_due_ = true;  // (done with the next step's first half: counted in that step's time)
  } else {
    t0 = Clock::now();
    integrate(secondHalfStep);
    timings_.integrate += since(t0);
  }
  if (effectActing()) {
    const double seconds = since(step_start);
    for (auto& e : effects_)
      if (e->acting()) e->stepTimed(*this, seconds);
  }
}

double Simulation::kineticEnergy() const {
  if (closing_due_) throw std::logic_error("kinetic energy read before the step's closing half kick (Simulation::finishStep)");
  double e = 0;
  for (std::size_t i = 0; i < p_.size(); ++i) e += p_.kineticEnergy(i);
  return e;
}

}  // namespace needle::dem
