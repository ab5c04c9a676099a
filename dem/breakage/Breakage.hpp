// The breakage effect (built only when a scene names "breakage"): on each tested step of a phase
// with breakage on, the internal loads at every particle's planes (InternalLoads), a break at the
// plane of largest stress relative to the strength where σ exceeds the tensile strength or τ
// the shear strength (one break per particle and step), the split into two capped daughters,
// and the records: /events, /histograms (aspect-ratio classes), /fines.
#pragma once
#include <nlohmann/json.hpp>

#include <optional>
#include <span>
#include <vector>

#include "dem/breakage/InternalLoads.hpp"
#include "dem/breakage/StressRecord.hpp"
#include "dem/math/CacheAligned.hpp"
#include "dem/output/ColumnTable.hpp"
#include "dem/sim/Simulation.hpp"
#include "dem/sim/WorkClock.hpp"

namespace needle::dem {

struct BreakageOptions {
  double spacing_radii = 1.0;  // plane spacing in particle radii (paper: R)
  double spacing = 0;          // or an absolute spacing, m
  bool check_both_sides = false;  // compute every plane from both sides and compare (debug)
  // Steps between break tests (1: every step). The contacts are recorded only on the steps
  // tested; a stress above the strength for fewer steps than this can be missed, and a break
  // is found up to k − 1 steps late (bench/results/dem-breakage-test-interval.md).
  long test_every = 1;
  std::vector<double> histogram_edges;  // aspect-ratio classes; empty: 0.5 .. (max AR + 0.5) in steps of 1
  StressRecordOptions stress;           // the particles' largest stress (every 0: not recorded)
  static BreakageOptions fromScene(const Scene& scene);
};

struct BreakEvent {
  double time, work;
  long long step, parent_id, daughter_1, daughter_2;
  int generation, mode;  // mode 1: tensile, 2: shear
  int planes_over, places_over;  // StrongestPlane's counts at the break
  double parent_length, parent_ar, length_1, length_2, ar_1, ar_2, cut_fraction, sigma, tau;
  Vec3 point;
};

// Whole steps while breakage is on, counted and timed by whether they tested for breaks
// (breakage.test_every). Compared within one run, whose host drift slows both kinds alike,
// their mean wall times say what the tests add to a step (added()).
struct BreakSteps {
  long tested = 0, untested = 0;
  double tested_time = 0, untested_time = 0;  // s
  bool bothRan() const { return tested > 0 && untested > 0; }
  // The mean step over the mean untested step, less 1 (NaN unless both kinds ran).
  double added() const;
};

class BreakageEffect final : public Effect {
 public:
  // `work`: the run's work clock, which stamps the events and records (it outlives the effect).
  BreakageEffect(const Scene& scene, Simulation& sim, const WorkClock& work);
  const char* name() const override { return "breakage"; }
  bool addsParticles() const override { return true; }
  void enterPhase(Simulation& sim, const PhaseSpec& ph) override { setOn(sim, ph.breakage); }
  bool acting() const override { return on_; }
  void beforeForces(Simulation& sim) override;
  void afterForces(Simulation& sim) override;
  void stepTimed(const Simulation& sim, double seconds) override;
  // The plane segments and strengths follow from each particle (updateSegments); the rest of
  // what it keeps per particle is made again each step.
  void particlesReordered(Simulation& sim, const std::vector<std::uint32_t>&) override { updateSegments(sim.particles()); }
  void sample(Simulation& sim) override;
  void write(const h5::Group& root) const override;
  void writeTimings(const h5::Group& timings) const override;
  void logTimings() const override;
  void save(ArchiveWriter& a) const override;
  void load(ArchiveReader& a, const Simulation& sim) override;

  // Breakage on or off (a phase's "breakage" key; tests set it directly). On: the next forces
  // record their contacts, and from then on those of every test_every-th step.
  void setOn(Simulation& sim, bool on);
  const BreakSteps& breakSteps() const { return break_steps_; }

  // The loads at particle i's planes from the contacts recorded in the last force computation.
  std::vector<PlaneLoad> loads(const Simulation& sim, std::size_t i, bool minus_side = false) const;
  const std::vector<BreakEvent>& events() const { return events_; }
  double finesMass() const { return fines_mass_; }
  const std::optional<StressRecord>& stressRecord() const { return stress_; }
  long long planesEvaluated() const { return planes_evaluated_; }
  struct Break {
    std::size_t particle;
    double s, sigma, tau;  // plane (axial, from the centre), its stresses
    int mode;
    int planes_over = 1, places_over = 1;  // StrongestPlane's counts
  };
  // Public for the tests: both ways of listing contacts must agree.
  // The wall contacts of every particle from the last force computation:
  // contacts[start[i] .. start[i+1]).
  struct WallContactsByParticle {
    std::vector<std::uint32_t> start, fill;
    std::vector<AxialContact> contacts;
    std::span<const AxialContact> of(std::size_t i) const { return {contacts.data() + start[i], start[i + 1] - start[i]}; }
  };
  static void indexWallContacts(const Simulation& sim, WallContactsByParticle& out);
  // Particle i's contacts (its touching pair slots in pair order, then its wall contacts),
  // through its incidence list: cheap when few particles need them.
  static void contactsOf(const Simulation& sim, const WallContactsByParticle& walls, std::size_t i,
                         std::vector<AxialContact>& out);
  // Every particle's contacts in the same order, in one pass over the pair list: cheaper when
  // many do. contacts[start[i] .. start[i+1]).
  struct ContactsByParticle {
    std::vector<std::uint32_t> start, fill;
    std::vector<AxialContact> contacts;
    std::span<const AxialContact> of(std::size_t i) const { return {contacts.data() + start[i], start[i + 1] - start[i]}; }
  };
  static void gatherContacts(const Simulation& sim, const WallContactsByParticle& walls, ContactsByParticle& out);
  // Splits the particles (each at most once), hands their contact histories to the daughters
  // holding the contact points, and rebuilds the neighbour list. Public for the hard-case tests.
  void applyBreaks(Simulation& sim, std::vector<Break> breaks);

 private:
  // Every particle's contacts' resultant for the first stress bound (resultant_, as
  // BoundInputs), from the pair kernel's sums and the wall contacts; false where the pair
  // kernel did not sum the contacts by segment (no capsule kernel).
  bool summarise(const Simulation& sim);
  // Each particle's plane segments (segments_), for the pair kernel: whenever particles change.
  void updateSegments(const Particles& p);
  RigidState state(const Simulation& sim, std::size_t i) const;
  double spacingOf(const Particles& p, std::size_t i) const;  // plane spacing, m
  // Splits particle b.particle in two (daughter 1 in its place); returns daughter 2's index.
  std::size_t split(Simulation& sim, const Break& b, long long id1, long long id2);
  // Each breakable particle's largest tensile stress over its planes, over the reference (the
  // scene's, or its tensile strength), from this step's contacts: the stress record's row.
  void recordStress(const Simulation& sim);

  BreakageOptions opt_;
  const WorkClock& work_;
  bool on_ = false;
  BreakSteps break_steps_;
  Vec3 gravity_;
  std::vector<double> tensile_, shear_, density_;  // per material
  WallContactsByParticle wall_contacts_;  // reused each step
  ContactsByParticle by_particle_;         // reused each step where many particles need their contacts
  AlignedVector<PlaneSegments> segments_;     // per particle: its planes in segments (count 0: unbreakable or too short)
  std::vector<double> density_of_, tensile_of_, shear_of_;  // per particle, from its material (for mayBreak)
  AlignedVector<double> resultant_;           // per particle, this step: n × kResultantStride
  std::vector<std::uint64_t> needs_contacts_;  // per particle, this step: not settled by the first bound
  std::vector<BreakEvent> events_;
  std::optional<StressRecord> stress_;
  double fines_mass_ = 0, initial_mass_ = 0, enabled_time_ = -1;
  long long next_id_ = 0, planes_evaluated_ = 0, planes_swept_ = 0, particle_steps_ = 0, contacts_listed_ = 0;
  ColumnTable histo_time_{std::vector<Column>{{"time", "s", ""}, {"work", "1", ""}, {"mean_ar", "1", "number-mean aspect ratio"},
                                              {"sd_ar", "1", "number standard deviation of the aspect ratio"},
                                              {"n_particles", "1", "", true}}};
  std::vector<double> counts_;  // rows × classes
  ColumnTable fines_{std::vector<Column>{{"time", "s", ""}, {"work", "1", ""},
                                         {"mass_fraction", "1", "capping losses as a fraction of the initial particle mass"}}};
};

}  // namespace needle::dem
