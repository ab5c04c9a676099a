// See Runner.hpp.
#include "dem/run/Runner.hpp"

#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <omp.h>

#include "common/errors/InputError.hpp"
#include "common/hdf5/H5File.hpp"
#include "common/io/AtomicOutput.hpp"
#include "common/provenance/Sha256.hpp"
#include "dem/output/ColumnTable.hpp"
#include "dem/output/Frames.hpp"
#include "dem/output/RunFolder.hpp"
#include "dem/scene/RunEstimate.hpp"
#include "dem/effects/EffectRegistry.hpp"
#include "dem/sim/Simulation.hpp"
#include "dem/sim/StateCheck.hpp"
#include "dem/sim/WorkClock.hpp"

namespace needle::dem {

namespace {

std::atomic<int> g_stop{0};
extern "C" void requestStop(int sig) { g_stop.store(sig); }

using Clock = std::chrono::steady_clock;

ColumnTable seriesTable() {
  return ColumnTable({{"time", "s", "simulated time"},
                      {"work", "1", "dimensionless work W since breakage was enabled (omega in rad/s)"},
                      {"kinetic_energy", "J", "translational + rotational"},
                      {"lid_z", "m", "lid height: its position against its normal, z for a lid facing down (0 without a lid)"},
                      {"lid_force", "N", "force the particles press on the lid with (0 without a lid)"},
                      {"torque", "N m", "torque of the particles on the impeller about its axis (0 without an impeller)"},
                      {"impeller_work", "J", "cumulative mechanical work of the impeller on the particles"},
                      {"n_particles", "1", "", true},
                      {"n_contacts", "1", "touching particle pairs", true},
                      {"n_wall_contacts", "1", "particle-wall contacts", true},
                      {"coordination", "1", "2 x touching pairs / particles"},
                      {"neighbor_skin", "m", "skin of the neighbour list in use (adaptive for rods unless the scene fixes it)"},
                      {"step", "1", "", true},
                      {"phase", "1", "index into the scene's phases", true}});
}

ColumnTable wallTable() {
  return ColumnTable({{"force_x", "N", "force of the particles on the wall"},
                      {"force_y", "N", ""},
                      {"force_z", "N", ""},
                      {"torque_x", "N m", "torque of the particles on the wall about its reference point"},
                      {"torque_y", "N m", ""},
                      {"torque_z", "N m", ""},
                      {"position", "m", "along its normal (planes)"},
                      {"work", "J", "cumulative work done by the wall on the particles"}});
}

struct State {
  std::size_t phase = 0;
  double phase_start_time = 0, revolutions = 0;  // impeller revolutions in this phase
  double phase_wall_start = 0;  // wall-clock seconds since the run began, at the phase start (in a checkpoint:
                                // since the checkpoint was written, so ≤ 0)
  long phase_start_step = 0;
  bool phase_begun = false;
  double servo_stress = 0;  // the lid servo's target stress while one is active, Pa
  bool breakage = false;    // breakage enabled in the current phase
};

struct Recorder {
  ColumnTable series = seriesTable();
  ColumnTable phases = ColumnTable({{"index", "1", "", true},
                                    {"start_time", "s", "simulated time at the start of the phase"},
                                    {"end_time", "s", ""},
                                    {"steps", "1", "", true},
                                    {"wall_seconds", "s", "wall-clock time the phase took"},
                                    {"particle_steps_per_second", "1/s", "particles x steps / wall_seconds"}});
  std::vector<ColumnTable> walls;
  std::vector<FrameEntry> frames;
  std::vector<double> snapshot_time;
  std::vector<long long> snapshot_step;
  std::vector<std::string> snapshot_file;
};

void writeSnapshot(const std::filesystem::path& file, const Simulation& sim) {
  const Particles& p = sim.particles();
  const std::size_t n = p.size();
  h5::Writer w(file);
  auto g = w.group("particles");
  g.attribute("time", sim.time());
  g.attribute("step", static_cast<long long>(sim.step()));
  std::vector<double> pos(3 * n), q(4 * n), v(3 * n), om(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    pos[3 * i] = p.x[i], pos[3 * i + 1] = p.y[i], pos[3 * i + 2] = p.z[i];
    q[4 * i] = p.qw[i], q[4 * i + 1] = p.qx[i], q[4 * i + 2] = p.qy[i], q[4 * i + 3] = p.qz[i];
    v[3 * i] = p.vx[i], v[3 * i + 1] = p.vy[i], v[3 * i + 2] = p.vz[i];
    om[3 * i] = p.wx[i], om[3 * i + 1] = p.wy[i], om[3 * i + 2] = p.wz[i];
  }
  g.column("id", std::vector<long long>(p.id.begin(), p.id.end()), "1");
  g.matrix("position", pos, n, 3, "m", "centre");
  g.matrix("orientation", q, n, 4, "1", "unit quaternion (w, x, y, z); body +z is the axis");
  g.matrix("velocity", v, n, 3, "m/s");
  g.matrix("omega", om, n, 3, "rad/s");
  g.column("radius", p.radius, "m");
  g.column("length", p.length, "m", "tip-to-tip");
  g.column("material", std::vector<long long>(p.material.begin(), p.material.end()), "1");
  g.column("parent_id", std::vector<long long>(p.parent_id.begin(), p.parent_id.end()), "1", "0: an original particle");
  g.column("generation", std::vector<long long>(p.generation.begin(), p.generation.end()), "1");
  w.commit();
}

// -4: the neighbour skin and its build step (AdaptiveSkin); -5: the timings, and a SHA-256 of
// the payload after it, so a damaged checkpoint is refused; -6: the break-test step counts
// with the breakage effect.
constexpr const char* kMagic = "needlebreak-dem-checkpoint-7";
constexpr std::size_t kDigestChars = 64;

void saveCheckpoint(const std::filesystem::path& file, Simulation& sim, const WorkClock& work, const State& st,
                    const Recorder& rec, const std::string& scene_sha) {
  ArchiveWriter a;
  a.put(std::string(kMagic));
  a.put(scene_sha);
  a.put(sim.time());
  a.put(sim.step());
  a.put(work.work());
  a.put(st);
  sim.particles().save(a);
  sim.neighbors().save(a);
  for (auto& w : sim.walls()) {
    std::vector<double> v;
    w->save(v);
    a.put(v);
  }
  for (auto& e : sim.effects()) e->save(a);
  rec.series.save(a);
  rec.phases.save(a);
  for (const auto& t : rec.walls) t.save(a);
  std::vector<double> ft;
  for (const auto& f : rec.frames) ft.push_back(f.time);
  a.put(ft);
  for (const auto& f : rec.frames) a.put(f.file);
  a.put(rec.snapshot_time);
  a.put(rec.snapshot_step);
  for (const auto& f : rec.snapshot_file) a.put(f);
  a.put(sim.timings());
  const std::string digest = sha256Hex(std::string_view(a.bytes().data(), a.bytes().size()));
  writeAtomically(
      file,
      [&](std::ostream& os) {
        os.write(a.bytes().data(), static_cast<std::streamsize>(a.bytes().size()));
        os.write(digest.data(), static_cast<std::streamsize>(digest.size()));
      },
      true);
}

void loadCheckpoint(const std::filesystem::path& file, Simulation& sim, WorkClock& work, State& st, Recorder& rec,
                    const std::string& scene_sha) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": checkpoint not found or unreadable");
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const bool intact = bytes.size() >= kDigestChars &&
                      std::string(bytes.end() - kDigestChars, bytes.end()) ==
                          sha256Hex(std::string_view(bytes.data(), bytes.size() - kDigestChars));
  if (intact) bytes.resize(bytes.size() - kDigestChars);
  ArchiveReader a(std::move(bytes));
  try {
    std::string magic, sha;
    a.get(magic);
    if (magic != kMagic)
      throw InputError(file.string() + ": not a needle-dem checkpoint of this version (expected \"" + kMagic +
                       "\", found \"" + magic.substr(0, 40) + "\"); rerun from the scene");
    if (!intact)
      throw InputError(file.string() + ": the checkpoint is damaged or incomplete (its SHA-256 does not match its "
                       "contents); rerun from the scene");
    a.get(sha);
    if (sha != scene_sha)
      throw InputError(file.string() + ": was written for a different scene (its SHA-256 differs); restart with the same scene file");
    double t = 0, w = 0;
    long step = 0;
    a.get(t);
    a.get(step);
    a.get(w);
    a.get(st);
    sim.setTime(t, step);
    work.set(w);
    sim.particles().load(a);
    sim.neighbors().load(a, sim.particles());
    for (auto& wall : sim.walls()) {
      std::vector<double> v;
      a.get(v);
      const double* ptr = v.data();
      wall->load(ptr);
    }
    // The walls' near particles from the loaded state (the checkpoint does not hold them), so the
    // walls do not scan every particle until the next neighbour build (thousands of steps in a
    // settled bed). Within twice the walls' reach, and for a travel of a whole skin: the list
    // rebuilds once a segment end has moved half a skin from where it was at the list's last
    // build, before the checkpoint, so from here an end may still move up to a whole skin (half a
    // skin back, half beyond).
    for (auto& wall : sim.walls()) wall->neighborsRebuilt(sim.particles(), 2 * sim.wallReach(), sim.neighbors().skin());
    for (auto& e : sim.effects()) e->load(a, sim);
    rec.series.load(a);
    rec.phases.load(a);
    for (auto& tbl : rec.walls) tbl.load(a);
    std::vector<double> ft;
    a.get(ft);
    rec.frames.clear();
    for (double tf : ft) {
      std::string f;
      a.get(f);
      rec.frames.push_back({tf, f});
    }
    a.get(rec.snapshot_time);
    a.get(rec.snapshot_step);
    rec.snapshot_file.assign(rec.snapshot_time.size(), "");
    for (auto& f : rec.snapshot_file) a.get(f);
    a.get(sim.timings());
    if (!a.done()) throw std::runtime_error("checkpoint: bytes left over after the state (written by a different needle-dem?)");
  } catch (const std::runtime_error& e) {
    if (dynamic_cast<const InputError*>(&e)) throw;
    throw InputError(file.string() + ": " + e.what());
  }
}

std::string formatSeconds(double s) {
  char buf[64];
  if (s < 120) std::snprintf(buf, sizeof buf, "%.0f s", s);
  else if (s < 7200) std::snprintf(buf, sizeof buf, "%.1f min", s / 60);
  else std::snprintf(buf, sizeof buf, "%.1f h", s / 3600);
  return buf;
}

}  // namespace

namespace {

// What the run holds at its end (vector capacities), so the per-particle cost including the
// contacts can be read off any run (at most 1 KiB per particle is the design target).
struct MemoryUse {
  std::size_t n = 1, kernel = 0, walls = 0;
  double per_particle = 0;
};

MemoryUse memoryUse(Simulation& sim) {
  MemoryUse m;
  for (const auto& wl : sim.walls()) m.walls += wl->bytes();
  m.n = std::max<std::size_t>(sim.particles().size(), 1);
  m.kernel = sim.kernel().bytes();
  m.per_particle = static_cast<double>(sim.particles().bytes() + sim.neighbors().bytes() + m.kernel + m.walls) / m.n;
  return m;
}

void writeMemory(const h5::Group& mem, Simulation& sim) {
  const MemoryUse m = memoryUse(sim);
  mem.attribute("particles_bytes", static_cast<long long>(sim.particles().bytes()));
  mem.attribute("neighbor_list_bytes", static_cast<long long>(sim.neighbors().bytes()));
  mem.attribute("pair_kernel_bytes", static_cast<long long>(m.kernel));
  mem.attribute("walls_bytes", static_cast<long long>(m.walls));
  mem.attribute("pairs", static_cast<long long>(sim.neighbors().pairs()));
  mem.attribute("bytes_per_particle", m.per_particle);
}

void writeTimings(const h5::Group& tim, const Simulation& sim) {
  const Timings& T = sim.timings();
  for (const auto& [name, v] : {std::pair{"pair", T.pair}, {"neighbor", T.neighbor}, {"walls", T.walls}, {"integrate", T.integrate},
                                {"body_forces", T.body}, {"effects", T.effects}, {"output", T.output}})
    tim.attribute(name, v);
  tim.attribute("neighbor_builds", static_cast<long long>(sim.neighbors().builds()));
  tim.attribute("particle_sorts", sim.sorts());
  tim.attribute("threads", static_cast<long long>(omp_get_max_threads()));
  for (const auto& e : sim.effects()) e->writeTimings(tim);
}

// Keeps SIGTERM, SIGINT and SIGHUP (a closed terminal) as a request to stop at the next step,
// and gives the old handlers back when the run ends.
class StopOnSignals {
 public:
  StopOnSignals() {
    g_stop = 0;
    struct sigaction sa {};
    sa.sa_handler = requestStop;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGTERM, &sa, &term_);
    sigaction(SIGINT, &sa, &int_);
    sigaction(SIGHUP, &sa, &hup_);
  }
  ~StopOnSignals() {
    sigaction(SIGTERM, &term_, nullptr);
    sigaction(SIGINT, &int_, nullptr);
    sigaction(SIGHUP, &hup_, nullptr);
  }
  StopOnSignals(const StopOnSignals&) = delete;
  StopOnSignals& operator=(const StopOnSignals&) = delete;

 private:
  struct sigaction term_ {}, int_ {}, hup_ {};
};

// One run of a scene, in its parts: the phases and their end conditions, the work clock, the
// records (series, frames, snapshots) and dem.h5, checkpoints, progress. The order of what is
// done between two steps is the trajectory's: keep it.
class SceneRun {
 public:
  SceneRun(const Scene& scene, const RunOptions& o, const Provenance& provenance);
  RunSummary run();

 private:
  void logStart();
  void sampleSeries();
  void checkState();
  void outputs(bool force);
  void beginPhase(const PhaseSpec& ph);
  void warnIfLidUnloaded(const PhaseSpec& ph) const;
  void advanceWork();
  bool phaseDone(const PhaseSpec& ph, double t_phase, long s_phase);
  void progress(const PhaseSpec& ph, double t_phase, long s_phase);
  void endPhase(const PhaseSpec& ph);
  void checkpoint();
  bool betweenSteps(const PhaseSpec& ph);  // false: stop stepping this phase
  void writeDemH5();
  void logEnd();

  const Scene& scene_;
  const RunOptions& o_;
  const Provenance& provenance_;
  const OutputSpec& os_;
  RunFolder folder_;
  std::string scene_sha_;
  WorkClock work_;  // (before sim_: its effects read it)
  Simulation sim_;
  Recorder rec_;
  State st_;
  Wall* lid_ = nullptr;
  Wall* impeller_ = nullptr;
  Vec3 impeller_axis_{0, 0, 1};
  double sigma_y_ = 0;
  RunSummary summary_;
  long last_checkpoint_step_ = -1;  // the last checkpoint this run wrote
  Clock::time_point wall_start_, last_progress_, last_checkpoint_;
  long step_at_start_ = 0, step_at_last_progress_ = 0;
  bool interrupted_ = false;
};

RunFolder::Options folderOptions(const Scene& scene, const RunOptions& o) {
  RunFolder::Options fo;
  fo.restart = o.restart;
  fo.replace = o.replace;
  fo.frames = o.frames && scene.output.frames_every > 0;
  fo.snapshots = scene.output.snapshot_every > 0;
  return fo;
}

SceneRun::SceneRun(const Scene& scene, const RunOptions& o, const Provenance& provenance)
    : scene_(scene),
      o_(o),
      provenance_(provenance),
      os_(scene.output),
      folder_(o.out.empty() ? scene.output.folder : o.out, folderOptions(scene, o), o.inputs),
      scene_sha_(sha256Hex(Provenance::canonical(scene.json))),
      sim_(scene, sceneEffects(work_)) {
  rec_.walls.assign(sim_.walls().size(), wallTable());
  if (o_.restart) {
    loadCheckpoint(*o_.restart, sim_, work_, st_, rec_, scene_sha_);
    std::vector<std::string> listed = rec_.snapshot_file;
    for (const auto& f : rec_.frames) listed.push_back(f.file);
    folder_.adoptCheckpointFiles(listed);
    spdlog::info("resumed from {} at t = {} s (step {}, phase {})", o_.restart->string(), sim_.time(), sim_.step(),
                 scene_.phases[std::min(st_.phase, scene_.phases.size() - 1)].name);
    // A phase under way goes on as it was: its effects act if they did (the phase start, which
    // tells them, is not run again).
    if (st_.phase_begun)
      for (auto& e : sim_.effects()) e->enterPhase(sim_, scene_.phases[st_.phase]);
  }
  lid_ = sim_.wallWithRole("lid");
  impeller_ = sim_.wallWithRole("impeller");
  for (const auto& ws : scene_.walls)
    if (ws.role == "impeller") impeller_axis_ = ws.axis;
  for (const auto& m : scene_.materials.materials) sigma_y_ = std::max(sigma_y_, m.tensile_strength);
}

void SceneRun::logStart() {
  spdlog::info("{}: {} particles ({}), {} walls; effects: {}", scene_.path.string(), sim_.particles().size(),
               sim_.particles().allSpheres() ? "spheres" : "spherocylinders", sim_.walls().size(), [&] {
                 std::string e;
                 for (const auto& x : sim_.builtEffects()) e += (e.empty() ? "" : ", ") + x;
                 return e;
               }());
  spdlog::info("memory: about {:.3g} MiB for the particles at the start ({:.0f} bytes each); this machine has {:.3g} GiB",
               kBytesPerParticle * sim_.particles().size() / (1024.0 * 1024.0), kBytesPerParticle,
               availableMemoryBytes() / (1024.0 * 1024.0 * 1024.0));
  spdlog::info("time step {:.4g} s = {:.1f} % of the Rayleigh time; neighbour skin {:.3g} m{}; {} thread(s)", sim_.dt(),
               100 * sim_.dt() / sim_.rayleighTime(), sim_.neighbors().skin(),
               sim_.adaptiveSkin()
                   ? fmt::format(" (adaptive, {:.3g} to {:.3g} m)", sim_.adaptiveSkin()->least, sim_.adaptiveSkin()->most)
                   : std::string(),
               omp_get_max_threads());
}

// One row of /series and of each wall's table (one row a step).
void SceneRun::sampleSeries() {
  if (rec_.series.rows() > 0 && rec_.series.column("step").back() == static_cast<double>(sim_.step())) return;
  std::size_t n = sim_.particles().size();
  double lid_pos = 0, lid_f = 0, torque = 0, imp_work = 0;
  if (lid_) {
    lid_pos = -lid_->position();  // a lid's normal points into the bed, down
    lid_f = norm(lid_->force());
  }
  if (impeller_) {
    torque = dot(impeller_->torque(), impeller_axis_);
    imp_work = impeller_->work();
  }
  rec_.series.append({sim_.time(), work_.work(), sim_.kineticEnergy(), lid_pos, lid_f, torque, imp_work, static_cast<double>(n),
                      static_cast<double>(sim_.pairContacts()), static_cast<double>(sim_.wallContacts()),
                      n ? 2.0 * sim_.pairContacts() / n : 0.0, sim_.neighbors().skin(), static_cast<double>(sim_.step()),
                      static_cast<double>(std::min(st_.phase, scene_.phases.size() - 1))});
  for (std::size_t k = 0; k < sim_.walls().size(); ++k) {
    const Wall& w = *sim_.walls()[k];
    rec_.walls[k].append({w.force().x, w.force().y, w.force().z, w.torque().x, w.torque().y, w.torque().z, w.position(), w.work()});
  }
}

// A blown-up state stops the run: the failing state goes to failed-state.h5 (for h5py), the
// last checkpoint (from a checked state) stays.
void SceneRun::checkState() {
  const auto fault = findStateFault(sim_.particles(), sim_.dt());
  if (!fault) return;
  const std::filesystem::path& out = folder_.path();
  writeSnapshot(out / "failed-state.h5", sim_);
  const bool kept = last_checkpoint_step_ >= 0 || (o_.restart && folder_.resumesInPlace());
  throw ComputationError(fmt::format(
      "{}: the run blew up at t = {:.6g} s (step {}, phase \"{}\"): {}. The time step ({:.3g} s, {:.0f} % of the "
      "Rayleigh time) may be too large for these contacts, or a wall moves too fast. The failing state is in {}; {}",
      scene_.path.string(), sim_.time(), sim_.step(), scene_.phases[std::min(st_.phase, scene_.phases.size() - 1)].name,
      describe(*fault), sim_.dt(), 100 * sim_.dt() / sim_.rayleighTime(), (out / "failed-state.h5").string(),
      kept ? "the last good state is the checkpoint " + folder_.checkpoint().string() +
                 (last_checkpoint_step_ >= 0 ? fmt::format(" (step {})", last_checkpoint_step_) : std::string(" (the restart's)"))
           : std::string("no checkpoint was written yet (output.checkpoint_minutes, checkpoint_every)")));
}

// The records due at this step (all of them when forced): series, effects' samples, frames, snapshots.
void SceneRun::outputs(bool force) {
  const auto t0 = Clock::now();
  const std::filesystem::path& out = folder_.path();
  const long s = sim_.step();
  const bool series = force || s % os_.series_every == 0;
  const bool frames = o_.frames && os_.frames_every > 0 && (force || s % os_.frames_every == 0);
  const bool snapshot = os_.snapshot_every > 0 && (force || s % os_.snapshot_every == 0);
  const bool histogram = os_.histogram_every > 0 && (force || s % os_.histogram_every == 0);
  if (series || frames || snapshot || histogram) sim_.finishStep();
  if (series) checkState();
  if (series) sampleSeries();
  if (histogram)
    for (auto& e : sim_.effects()) e->sample(sim_);
  if (frames) {
    char name[64];
    std::snprintf(name, sizeof name, "frames/frame_%09ld.vtp", s);
    if (rec_.frames.empty() || rec_.frames.back().file != name) {
      writeVtpFrame(out / name, sim_.particles(), sim_.time());
      rec_.frames.push_back({sim_.time(), name});
    }
  }
  if (snapshot) {
    char name[64];
    std::snprintf(name, sizeof name, "snapshots/snapshot_%09ld.h5", s);
    if (rec_.snapshot_file.empty() || rec_.snapshot_file.back() != name) {
      writeSnapshot(out / name, sim_);
      rec_.snapshot_time.push_back(sim_.time());
      rec_.snapshot_step.push_back(s);
      rec_.snapshot_file.push_back(name);
    }
  }
  sim_.timings().output += std::chrono::duration<double>(Clock::now() - t0).count();
}

// A phase's start: its wall actions, the effects told (breakage on or off), and the first sample
// of those that act.
void SceneRun::beginPhase(const PhaseSpec& ph) {
  st_.phase_begun = true;
  st_.phase_start_time = sim_.time();
  st_.phase_start_step = sim_.step();
  st_.revolutions = 0;
  st_.phase_wall_start = std::chrono::duration<double>(Clock::now() - wall_start_).count();
  for (const auto& [name, act] : ph.walls) {
    Wall* w = sim_.wall(name);
    if (act.stop) {
      w->setRotation(0);
      w->setVelocity({});
      if (w == lid_) st_.servo_stress = 0;
    }
    if (act.rotate_rad_s) w->setRotation(*act.rotate_rad_s);
    if (act.velocity) w->setVelocity(*act.velocity);
    if (act.servo_stress || act.servo_force) {
      const double force = act.servo_force ? *act.servo_force : *act.servo_stress * act.servo_area;
      w->setServo(force, act.servo_max_speed, act.servo_direction);
      if (w == lid_) st_.servo_stress = act.servo_stress ? *act.servo_stress : 0.0;
    }
  }
  st_.breakage = ph.breakage;
  spdlog::info("phase {}/{} \"{}\" begins at t = {:.6g} s", st_.phase + 1, scene_.phases.size(), ph.name, sim_.time());
  if (ph.breakage) warnIfLidUnloaded(ph);
  for (auto& e : sim_.effects()) e->enterPhase(sim_, ph);
  for (auto& e : sim_.effects())
    if (e->acting()) e->sample(sim_);  // e.g. the distribution as breakage starts (W = 0)
}

// Below this share of its servo target the lid is not yet pressing on the bed (a loaded lid's
// force stays within about 5 % of the target on the shipped cells).
constexpr double kLoadedLidShare = 0.8;

// Breakage switched on before the lid carries its load: W (Eq. 11) counts sigma_lid from the
// first step, yet the bed is not under it, and the paper lets particles break only once the bed is
// steady under the lid (section 3.5). A warning, not a refusal: a scene may mean it.
void SceneRun::warnIfLidUnloaded(const PhaseSpec& ph) const {
  const double target = lid_ ? lid_->servoTarget() : 0.0;
  if (target <= 0) return;
  const double f = norm(lid_->force());
  if (f >= kLoadedLidShare * target) return;
  spdlog::warn("phase \"{}\" turns breakage on while the lid carries {:.0f} % of its servo load ({:.3g} of {:.3g} N): "
               "the bed is not yet under sigma_lid, yet W counts it; end the compression on \"until\": "
               "{{\"lid_force_reaches\": ...}} and agitate to steady before breakage",
               ph.name, 100 * f / target, f, target);
}

// The work clock (Eq. 11): W advances while breakage is on, at the impeller's rate and the lid stress.
void SceneRun::advanceWork() {
  if (st_.breakage && impeller_ && sigma_y_ > 0)
    work_.add(std::abs(impeller_->rotationRate()) * st_.servo_stress / sigma_y_ * sim_.dt());
}

// The phase's end conditions at this step.
bool SceneRun::phaseDone(const PhaseSpec& ph, double t_phase, long s_phase) {
  bool done = false;
  if (ph.duration && t_phase >= *ph.duration - 0.5 * sim_.dt()) done = true;
  if (ph.steps && s_phase >= *ph.steps) done = true;
  if (ph.max_time && t_phase >= *ph.max_time) {
    done = true;
    spdlog::warn("phase \"{}\" reached its max_time {} s before its condition", ph.name, *ph.max_time);
  }
  if (s_phase % ph.check_every == 0 && (!ph.min_time || t_phase >= *ph.min_time)) {
    if (ph.kinetic_energy_below) {
      sim_.finishStep();
      if (sim_.kineticEnergy() < *ph.kinetic_energy_below) done = true;
    }
    if (ph.lid_force_reaches && lid_ && norm(lid_->force()) >= *ph.lid_force_reaches) done = true;
    if (ph.revolutions && st_.revolutions >= *ph.revolutions) done = true;
  }
  return done;
}

// A progress line every output.progress_seconds of wall time.
void SceneRun::progress(const PhaseSpec& ph, double t_phase, long s_phase) {
  const auto now = Clock::now();
  if (std::chrono::duration<double>(now - last_progress_).count() < os_.progress_seconds) return;
  sim_.finishStep();  // (it may print the kinetic energy)
  // The rate since the last line (the run's mean hides a slower phase behind a fast start).
  const double since = std::chrono::duration<double>(now - last_progress_).count();
  const double rate = (sim_.step() - step_at_last_progress_) / since;
  last_progress_ = now;
  step_at_last_progress_ = sim_.step();
  const double elapsed = std::chrono::duration<double>(now - wall_start_).count();
  double fraction = -1;
  if (ph.steps) fraction = static_cast<double>(s_phase) / *ph.steps;
  else if (ph.duration) fraction = t_phase / *ph.duration;
  else if (ph.revolutions) fraction = st_.revolutions / *ph.revolutions;
  const double in_phase = elapsed - st_.phase_wall_start;
  std::string eta = fraction > 0 ? ", phase ETA " + formatSeconds((1 - fraction) / fraction * in_phase) : "";
  if (ph.kinetic_energy_below) eta += fmt::format(", KE {:.3g} J (target {:.3g})", sim_.kineticEnergy(), *ph.kinetic_energy_below);
  spdlog::info("[{}] t = {:.6g} s, step {}{}, {:.3g} steps/s ({:.3g} particle-steps/s){}", ph.name, sim_.time(), sim_.step(),
               fraction >= 0 ? fmt::format(" ({:.0f} % of phase)", 100 * std::min(1.0, fraction)) : "", rate,
               rate * sim_.particles().size(), eta);
}

// A phase's end: its last series row and its row of /phases.
void SceneRun::endPhase(const PhaseSpec& ph) {
  if (sim_.step() % os_.series_every != 0) sampleSeries();  // every phase ends on a series row
  const double wall_now = std::chrono::duration<double>(Clock::now() - wall_start_).count();
  const double secs = wall_now - st_.phase_wall_start;
  const long steps = sim_.step() - st_.phase_start_step;
  rec_.phases.append({static_cast<double>(st_.phase), st_.phase_start_time, sim_.time(), static_cast<double>(steps), secs,
                      secs > 0 ? steps * static_cast<double>(sim_.particles().size()) / secs : 0.0});
  spdlog::info("phase \"{}\" ended at t = {:.6g} s after {} steps in {:.3g} s of wall time", ph.name, sim_.time(), steps, secs);
  st_.phase += 1;
  st_.phase_begun = false;
}

void SceneRun::checkpoint() {
  // The phase's wall clock as seconds before this run's start, so that a resumed run reports
  // the phase's whole wall time (its own clock starts at zero).
  State saved = st_;
  saved.phase_wall_start -= std::chrono::duration<double>(Clock::now() - wall_start_).count();
  checkState();
  saveCheckpoint(summary_.checkpoint, sim_, work_, saved, rec_, scene_sha_);
  last_checkpoint_ = Clock::now();
  last_checkpoint_step_ = sim_.step();
}

// What is done between two steps (on one thread: Simulation::advanceWhile): outputs, the
// phase's end, progress, checkpoints, a stop request; false to stop stepping.
bool SceneRun::betweenSteps(const PhaseSpec& ph) {
  outputs(false);
  const double t_phase = sim_.time() - st_.phase_start_time;
  const long s_phase = sim_.step() - st_.phase_start_step;
  if (impeller_) st_.revolutions += std::abs(impeller_->rotationRate()) * sim_.dt() / (2 * std::numbers::pi);
  const bool done = phaseDone(ph, t_phase, s_phase);
  progress(ph, t_phase, s_phase);
  const auto now = Clock::now();
  const bool checkpoint_due =
      (os_.checkpoint_every > 0 && sim_.step() % os_.checkpoint_every == 0) ||
      (os_.checkpoint_minutes > 0 && std::chrono::duration<double>(now - last_checkpoint_).count() >= 60 * os_.checkpoint_minutes);
  const bool stop = g_stop.load() != 0 || (o_.stop_after_steps && sim_.step() - step_at_start_ >= *o_.stop_after_steps);
  if (done || checkpoint_due || stop) sim_.finishStep();
  if (done) endPhase(ph);
  if (checkpoint_due || stop) checkpoint();
  if (stop) {
    summary_.interrupted = true;
    summary_.steps = sim_.step();
    summary_.time = sim_.time();
    spdlog::warn("stopped at t = {:.6g} s (step {}); checkpoint written to {}; continue with --restart {}", sim_.time(),
                 sim_.step(), summary_.checkpoint.string(), summary_.checkpoint.string());
    interrupted_ = true;
    return false;
  }
  if (done) return false;
  advanceWork();
  return true;
}

RunSummary SceneRun::run() {
  logStart();
  const StopOnSignals signals;
  summary_.checkpoint = folder_.checkpoint();
  wall_start_ = Clock::now();
  last_progress_ = last_checkpoint_ = wall_start_;
  step_at_start_ = step_at_last_progress_ = sim_.step();
  if (!o_.restart) outputs(true);
  // Between the steps that nothing reads (most), a step's closing half kick is done with the
  // next step's first half (Simulation::deferClosingKick), one pass over the particles where
  // there were two (bench/results/HISTORY.md, "Changes kept"); each read below finishes the
  // step first.
  sim_.deferClosingKick(true);
  while (st_.phase < scene_.phases.size()) {
    const PhaseSpec& ph = scene_.phases[st_.phase];
    if (!st_.phase_begun) beginPhase(ph);
    advanceWork();
    sim_.advanceWhile([&] { return betweenSteps(ph); });
    if (interrupted_) return summary_;
  }
  sim_.finishStep();
  sim_.deferClosingKick(false);
  outputs(true);
  writeDemH5();
  logEnd();
  summary_.steps = sim_.step();
  summary_.time = sim_.time();
  summary_.dem_h5 = folder_.path() / "dem.h5";
  return summary_;
}

// frames.pvd, then dem.h5, written only now that the run is complete: a folder with dem.h5
// holds a whole run.
void SceneRun::writeDemH5() {
  const auto t0 = Clock::now();
  const std::filesystem::path& out = folder_.path();
  if (!rec_.frames.empty()) writePvd(out / "frames.pvd", rec_.frames);
  h5::Writer w(out / "dem.h5");
  w.root().attribute("schema", std::string("needlebreak.dem/1"));
  rec_.series.write(w.group("series"));
  {
    auto g = w.group("phases");
    rec_.phases.write(g);
    std::vector<std::string> names;
    for (const auto& ph : scene_.phases) names.push_back(ph.name);
    g.texts("name", names);
  }
  auto walls = w.group("walls");
  for (std::size_t k = 0; k < sim_.walls().size(); ++k) {
    auto g = walls.subgroup(sim_.walls()[k]->name());
    g.attribute("type", scene_.walls[k].type);
    g.attribute("role", scene_.walls[k].role.empty() ? std::string("none") : scene_.walls[k].role);
    rec_.walls[k].write(g);
  }
  auto snaps = w.group("snapshots");
  snaps.column("time", rec_.snapshot_time, "s");
  snaps.column("step", rec_.snapshot_step, "1");
  snaps.texts("file", rec_.snapshot_file);
  for (std::size_t k = 0; k < rec_.snapshot_file.size(); ++k)
    snaps.externalLink(std::filesystem::path(rec_.snapshot_file[k]).stem().string(), rec_.snapshot_file[k], "/particles");
  for (auto& e : sim_.effects()) e->write(w.root());
  writeTimings(w.group("timings"), sim_);
  writeMemory(w.group("memory"), sim_);
  w.group("scene").text("json", Provenance::canonical(scene_.json));
  provenance_.write(w.group("provenance"));
  w.root().attribute("time_step", sim_.dt());
  w.commit();
  sim_.timings().output += std::chrono::duration<double>(Clock::now() - t0).count();
  folder_.removeCheckpoint();  // a finished run needs no checkpoint
}

void SceneRun::logEnd() {
  const Timings& T = sim_.timings();
  const double total = std::chrono::duration<double>(Clock::now() - wall_start_).count();
  spdlog::info("done: t = {:.6g} s in {} steps, {:.3g} s of wall time ({:.3g} particle-steps/s)", sim_.time(), sim_.step(), total,
               (sim_.step() - step_at_start_) * static_cast<double>(sim_.particles().size()) / total);
  const double tt = std::max(T.total(), 1e-30);
  spdlog::info("time: pair {:.3g} s ({:.0f} %), neighbour {:.3g} s ({:.0f} %, {} builds), walls {:.3g} s ({:.0f} %), integrate "
               "{:.3g} s ({:.0f} %, with the body forces and the list's move check), body forces {:.3g} s (outside steps), "
               "effects {:.3g} s, output {:.3g} s",
               T.pair, 100 * T.pair / tt, T.neighbor, 100 * T.neighbor / tt, sim_.neighbors().builds(), T.walls,
               100 * T.walls / tt, T.integrate, 100 * T.integrate / tt, T.body, T.effects, T.output);
  for (const auto& e : sim_.effects()) e->logTimings();
  const MemoryUse m = memoryUse(sim_);
  spdlog::info("memory: {:.0f} bytes per particle (particles {:.0f}, neighbour list {:.0f} with {:.2f} pairs per particle, "
               "pair kernel {:.0f}, walls {:.0f})",
               m.per_particle, sim_.particles().bytes() / double(m.n), sim_.neighbors().bytes() / double(m.n),
               sim_.neighbors().pairs() / double(m.n), m.kernel / double(m.n), m.walls / double(m.n));
}

}  // namespace

RunSummary runScene(const Scene& scene, const RunOptions& o, const Provenance& provenance) {
  SceneRun run(scene, o, provenance);
  return run.run();
}

}  // namespace needle::dem
