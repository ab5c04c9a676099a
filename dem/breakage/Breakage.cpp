// See Breakage.hpp.
#include "dem/breakage/Breakage.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <limits>
#include <span>
#include <unordered_map>
#include <cmath>

#include "common/errors/InputError.hpp"
#include "common/json/JsonInput.hpp"
#include "dem/contact/CapsuleContacts.hpp"
#include "dem/parallel/Parallel.hpp"

namespace needle::dem {

BreakageOptions BreakageOptions::fromScene(const Scene& scene) {
  BreakageOptions o;
  o.histogram_edges = scene.output.histogram_edges;
  if (scene.breakage.is_null()) return o;
  const JsonInput j(scene.breakage, scene.path.string(), "/breakage");
  j.allowOnly({"plane_spacing_radii", "plane_spacing", "check_both_sides", "test_every", "stress_every", "stress_reference",
               "stress_edges", "notes"});
  if (j.has("plane_spacing_radii") && j.has("plane_spacing")) j.fail("give the plane spacing once, in radii or in m");
  if (auto v = j.find("plane_spacing_radii")) o.spacing_radii = v->positive();
  if (auto v = j.find("plane_spacing")) o.spacing = v->positive();
  if (auto v = j.find("check_both_sides")) o.check_both_sides = v->boolean();
  if (auto v = j.find("test_every")) o.test_every = v->integerAtLeast(1);
  if (auto v = j.find("stress_every")) o.stress.every = v->integerAtLeast(1);
  if (auto v = j.find("stress_reference")) o.stress.reference = v->positive();
  if (auto v = j.find("stress_edges")) {
    o.stress.edges = v->numbers();
    if (o.stress.edges.size() < 2) v->fail("needs at least 2 edges");
    for (std::size_t k = 1; k < o.stress.edges.size(); ++k)
      if (!(o.stress.edges[k] > o.stress.edges[k - 1])) v->at(k).fail("edges must increase strictly");
  }
  if ((j.has("stress_reference") || j.has("stress_edges")) && o.stress.every == 0)
    j.fail("stress_reference and stress_edges need stress_every (the steps between records)");
  if (o.stress.every > 0 && o.stress.every % o.test_every != 0)
    j.fail("stress_every (" + std::to_string(o.stress.every) + ") must be a multiple of test_every (" +
           std::to_string(o.test_every) + "): the contacts are recorded only on the steps tested");
  if (o.stress.every > 0 && o.stress.edges.empty())
    for (int k = 0; k <= 150; ++k) o.stress.edges.push_back(0.01 * k);  // 0 to 1.5 of the reference
  return o;
}

double BreakSteps::added() const {
  if (!bothRan()) return std::numeric_limits<double>::quiet_NaN();
  const double all = (tested_time + untested_time) / static_cast<double>(tested + untested);
  return all / (untested_time / static_cast<double>(untested)) - 1;
}

BreakageEffect::BreakageEffect(const Scene& scene, Simulation& sim, const WorkClock& work)
    : opt_(BreakageOptions::fromScene(scene)), work_(work) {
  gravity_ = scene.has("gravity") ? scene.gravity : Vec3{};
  for (const auto& m : scene.materials.materials) {
    tensile_.push_back(m.tensile_strength);
    shear_.push_back(m.shear_strength);
    density_.push_back(m.density);
  }
  const Particles& p = sim.particles();
  for (std::size_t i = 0; i < p.size(); ++i) {
    initial_mass_ += p.mass[i];
    next_id_ = std::max(next_id_, p.id[i] + 1);
  }
  bool any = false;
  for (std::size_t i = 0; i < p.size() && !any; ++i) any = tensile_[p.material[i]] > 0;
  if (!any) spdlog::warn("breakage is named but no particle material has a tensile_strength: nothing can break");
  updateSegments(p);
  sim.setPlaneSegments(&segments_);
  if (opt_.stress.every > 0) stress_.emplace(opt_.stress);
  if (opt_.histogram_edges.empty()) {
    double ar_max = 1;
    for (std::size_t i = 0; i < p.size(); ++i) ar_max = std::max(ar_max, p.aspectRatio(i));
    for (double e = 0.5; e <= std::ceil(ar_max) + 0.5 + 1e-9; e += 1.0) opt_.histogram_edges.push_back(e);
  }
}

double BreakageEffect::spacingOf(const Particles& p, std::size_t i) const {
  return opt_.spacing > 0 ? opt_.spacing : opt_.spacing_radii * p.radius[i];
}

void BreakageEffect::updateSegments(const Particles& p) {
  const std::size_t n = p.size();
  segments_.resize(n);
  density_of_.resize(n), tensile_of_.resize(n), shear_of_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const int m = p.material[i];
    segments_[i] = tensile_[m] > 0 ? planeSegments(p.radius[i], p.half[i], spacingOf(p, i)) : PlaneSegments{};
    density_of_[i] = density_[m], tensile_of_[i] = tensile_[m], shear_of_[i] = shear_[m];
  }
}

RigidState BreakageEffect::state(const Simulation& sim, std::size_t i) const {
  const Particles& p = sim.particles();
  return {p.position(i), p.axis(i), p.omega(i), gravity_, p.radius[i], p.half[i], density_[p.material[i]]};
}

void BreakageEffect::indexWallContacts(const Simulation& sim, WallContactsByParticle& out) {
  const std::size_t n = sim.particles().size();
  const auto& walls = sim.wallContactRecord();
  out.start.assign(n + 1, 0);
  for (const WallContact& w : walls) ++out.start[w.particle + 1];
  for (std::size_t i = 0; i < n; ++i) out.start[i + 1] += out.start[i];
  out.contacts.resize(out.start[n]);
  out.fill.assign(out.start.begin(), out.start.end() - 1);
  for (const WallContact& w : walls) out.contacts[out.fill[w.particle]++] = {w.point, w.force};
}

void BreakageEffect::contactsOf(const Simulation& sim, const WallContactsByParticle& walls, std::size_t i,
                                std::vector<AxialContact>& out) {
  // Through the particle's incidence list: only the particles the first bound cannot settle
  // get here, so there is no per-step copy of every contact.
  const NeighborList& nl = sim.neighbors();
  const ContactHistory& h = nl.history();
  out.clear();
  if (h.recorded())
    for (std::uint32_t e = nl.start_[i]; e < nl.start_[i + 1]; ++e) {
      const std::uint32_t k = nl.incidence_[e] >> 1;
      const std::uint8_t on = h.touching[k];
      if (!on) continue;
      const double sign = (nl.incidence_[e] & 1) ? -1.0 : 1.0;  // the record holds the force on the first
      for (int slot = 0; slot < 3; ++slot) {
        if (!(on & (1 << slot))) continue;
        const double* r = h.record(k, slot);
        out.push_back({{r[0], r[1], r[2]}, {sign * r[3], sign * r[4], sign * r[5]}});
      }
    }
  const auto w = walls.of(i);
  out.insert(out.end(), w.begin(), w.end());
}

void BreakageEffect::gatherContacts(const Simulation& sim, const WallContactsByParticle& walls, ContactsByParticle& out) {
  // One pass over the pair list in order (sequential memory) counts the touching slots per
  // particle, a second fills them in, then the wall contacts.
  const Particles& p = sim.particles();
  const NeighborList& nl = sim.neighbors();
  const ContactHistory& h = nl.history();
  const std::size_t n = p.size(), P = nl.pairs();
  const bool pairs = h.recorded();
  out.start.assign(n + 1, 0);
  static constexpr std::uint8_t kSlots[8] = {0, 1, 1, 2, 1, 2, 2, 3};  // bits set in a 3-bit mask
  if (pairs)
    for (std::size_t k = 0; k < P; ++k)
      if (const std::uint8_t on = h.touching[k]) {
        out.start[nl.first_[k] + 1] += kSlots[on & 7];
        out.start[nl.second_[k] + 1] += kSlots[on & 7];
      }
  for (std::size_t i = 0; i < n; ++i) out.start[i + 1] += out.start[i] + (walls.start[i + 1] - walls.start[i]);
  out.contacts.resize(out.start[n]);
  out.fill.assign(out.start.begin(), out.start.end() - 1);
  if (pairs)
    for (std::size_t k = 0; k < P; ++k) {
      const std::uint8_t on = h.touching[k];
      if (!on) continue;
      for (int slot = 0; slot < 3; ++slot) {
        if (!(on & (1 << slot))) continue;
        const double* r = h.record(k, slot);
        const Vec3 point{r[0], r[1], r[2]}, force{r[3], r[4], r[5]};  // force on the first particle
        out.contacts[out.fill[nl.first_[k]]++] = {point, force};
        out.contacts[out.fill[nl.second_[k]]++] = {point, -1.0 * force};
      }
    }
  for (std::size_t i = 0; i < n; ++i)
    for (const AxialContact& w : walls.of(i)) out.contacts[out.fill[i]++] = w;
}

bool BreakageEffect::summarise(const Simulation& sim) {
  const auto& sums = sim.kernel().pairSums();
  const Particles& p = sim.particles();
  const std::size_t n = p.size();
  if (sim.kernel().segmentSums().size() != kSegmentSums * n || sums.size() != 6 * n) return false;
  resultant_.assign(kResultantStride * n, 0.0);
  for (std::size_t i = 0; i < n; ++i) std::copy_n(&sums[6 * i], 6, &resultant_[kResultantStride * i]);
  for (const WallContact& w : sim.wallContactRecord()) {  // (the segment sums hold them already)
    const std::size_t i = w.particle;
    const Vec3 m = cross(w.point - p.position(i), w.force);
    double* s = &resultant_[kResultantStride * i];
    s[0] += w.force.x, s[1] += w.force.y, s[2] += w.force.z, s[3] += m.x, s[4] += m.y, s[5] += m.z;
  }
  return true;
}

std::vector<PlaneLoad> BreakageEffect::loads(const Simulation& sim, std::size_t i, bool minus_side) const {
  WallContactsByParticle walls;  // indexed afresh: this is a diagnostic, not the per-step path
  indexWallContacts(sim, walls);
  std::vector<AxialContact> c;
  contactsOf(sim, walls, i, c);
  const Particles& p = sim.particles();
  return internalLoads(state(sim, i), c, breakagePlanes(p.radius[i], p.half[i], spacingOf(p, i)), minus_side);
}

void BreakageEffect::setOn(Simulation& sim, bool on) {
  if (on && !on_ && opt_.test_every > 1)
    spdlog::info("breakage tested every {} steps ({:.3g} s; breakage.test_every)", opt_.test_every,
                 static_cast<double>(opt_.test_every) * sim.dt());
  on_ = on;
  sim.recordContacts(on);
}

void BreakageEffect::beforeForces(Simulation& sim) {
  if (on_) sim.recordContacts(sim.step() % opt_.test_every == 0);
}

void BreakageEffect::stepTimed(const Simulation& sim, double seconds) {
  const bool tested = sim.recordingContacts();
  (tested ? break_steps_.tested_time : break_steps_.untested_time) += seconds;
  ++(tested ? break_steps_.tested : break_steps_.untested);
}

void BreakageEffect::afterForces(Simulation& sim) {
  if (!on_) return;
  if (enabled_time_ < 0) enabled_time_ = sim.time();  // the first step with breakage on, tested or not
  if (!sim.recordingContacts()) return;
  indexWallContacts(sim, wall_contacts_);
  Particles& p = sim.particles();
  const std::size_t n = p.size();
  using Decision = Break;
  std::vector<Decision> breaks;
  long long swept = 0;
  // First the bound from the sums the force kernels formed, for every particle: most end
  // there, before their planes or contacts are listed.
  long long planes = 0;
  for (const PlaneSegments& g : segments_) planes += static_cast<long long>(g.planes);  // (none where unbreakable)
  needs_contacts_.resize(n);
  const bool summed = !opt_.check_both_sides && summarise(sim);
  if (summed) {
    const BoundInputs in{n, p.ax.data(), p.ay.data(), p.az.data(), p.wx.data(), p.wy.data(), p.wz.data(),
                         p.radius.data(), p.half.data(), segments_.data(), resultant_.data(),
                         sim.kernel().segmentSums().data(),
                         density_of_.data(), tensile_of_.data(), shear_of_.data()};
    mayBreak(in, needs_contacts_.data());
  } else {
    for (std::size_t i = 0; i < n; ++i) needs_contacts_[i] = segments_[i].count > 0;
  }
  long long needing = 0;
  for (std::size_t i = 0; i < n; ++i) needing += static_cast<long long>(needs_contacts_[i]);
  // The contacts of the rest: each one's own through its incidence list, or one pass over all
  // pairs when most need them: the full pass costs the same whatever the share, the incidence
  // lists grow with it, and on the agitated bed the two cross between a third and all of the
  // particles, hence 0.6 (bench/results/HISTORY.md, "Numbers behind the source comments").
  const bool all_gathered = needing > static_cast<long long>(0.6 * static_cast<double>(n));
  if (all_gathered) gatherContacts(sim, wall_contacts_, by_particle_);
#pragma omp parallel if (runParallel(n))
  {
    std::vector<Decision> mine;
    // Work space per thread, grown once: this loop runs every step.
    std::vector<double> s;
    std::vector<PlaneLoad> L, M;
    std::vector<std::pair<double, std::uint32_t>> scratch;
    BreakTestWork buckets;
    std::vector<AxialContact> own;
    ContactResultant resultant;
#pragma omp for schedule(dynamic, 64) reduction(+ : swept) nowait
    for (std::size_t i = 0; i < n; ++i) {
      if (!needs_contacts_[i]) continue;
      const int mat = p.material[i];
      const RigidState st = state(sim, i);
      breakagePlanes(p.radius[i], p.half[i], spacingOf(p, i), s);
      std::span<const AxialContact> mine_c;
      if (all_gathered) {
        mine_c = by_particle_.of(i);
      } else {
        contactsOf(sim, wall_contacts_, i, own);
        mine_c = own;
      }
      if (opt_.check_both_sides) {
        L.resize(s.size());
        M.resize(s.size());
        internalLoads(st, mine_c, s, false, L, scratch);
        internalLoads(st, mine_c, s, true, M, scratch);
        for (std::size_t k = 0; k < L.size(); ++k) {
          const double scale = 1e-9 * (1 + norm(L[k].force)), mscale = 1e-9 * (1 + norm(L[k].moment));
          if (norm(L[k].force + M[k].force) > scale || norm(L[k].moment + M[k].moment) > mscale + 1e-9 * p.length[i] * norm(L[k].force))
            spdlog::error("breakage: loads of particle {} at plane {} differ between its two sides", p.id[i], k);
        }
      }
      if (summed) {
        const double* c = &resultant_[kResultantStride * i];
        resultant = {{c[0], c[1], c[2]}, {c[3], c[4], c[5]}};
      }
      const StrongestPlane best =
          strongestPlane(st, mine_c, s, tensile_[mat], shear_[mat], buckets, summed ? &resultant : nullptr);
      if (!best.bounded) swept += static_cast<long long>(s.size());
      if (best.plane >= 0)
        mine.push_back({i, s[best.plane], best.sigma, best.tau, best.mode, best.planes_over, best.places_over});
    }
#pragma omp critical
    breaks.insert(breaks.end(), mine.begin(), mine.end());
  }
  planes_evaluated_ += planes;
  planes_swept_ += swept;
  contacts_listed_ += needing;
  particle_steps_ += static_cast<long long>(n);
  if (stress_ && stress_->due(sim.step())) recordStress(sim);  // before the breaks change the particles
  if (!breaks.empty()) applyBreaks(sim, std::move(breaks));
}

void BreakageEffect::recordStress(const Simulation& sim) {
  const Particles& p = sim.particles();
  ContactsByParticle contacts;
  gatherContacts(sim, wall_contacts_, contacts);
  std::vector<double> ratios, planes;
  std::vector<PlaneLoad> loads;
  std::vector<std::pair<double, std::uint32_t>> scratch;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (segments_[i].count == 0 || !(tensile_of_[i] > 0)) continue;
    breakagePlanes(p.radius[i], p.half[i], spacingOf(p, i), planes);
    loads.resize(planes.size());
    internalLoads(state(sim, i), contacts.of(i), planes, false, loads, scratch);
    double sigma = 0;
    for (const PlaneLoad& L : loads) sigma = std::max(sigma, L.sigma);
    ratios.push_back(sigma / (stress_->reference() > 0 ? stress_->reference() : tensile_of_[i]));
  }
  stress_->add(sim.time(), work_.work(), ratios);
}

void BreakageEffect::applyBreaks(Simulation& sim, std::vector<Break> breaks) {
  std::sort(breaks.begin(), breaks.end(), [](const Break& a, const Break& b) { return a.particle < b.particle; });
  Particles& p = sim.particles();
  NeighborList& nl = sim.neighbors();
  ContactHistory& h = nl.history();
  // New ids, and for each breaking particle its cut, to place its contacts on a daughter.
  std::vector<long long> id1(breaks.size()), id2(breaks.size());
  std::unordered_map<std::size_t, std::size_t> which;  // particle index -> entry in breaks
  for (std::size_t b = 0; b < breaks.size(); ++b) {
    id1[b] = next_id_++;
    id2[b] = next_id_++;
    which[breaks[b].particle] = b;
  }
  auto newId = [&](std::size_t particle, const Vec3& point) {
    const auto it = which.find(particle);
    if (it == which.end()) return p.id[particle];
    const Break& b = breaks[it->second];
    return dot(point - p.position(particle), p.axis(particle)) < b.s ? id1[it->second] : id2[it->second];
  };
  // Every touching pair with a breaking particle: its slots go to the pair of new ids that
  // holds each contact point (both sides may have broken in this step).
  if (h.recorded()) {
    struct Moved {
      long long a = 0, b = 0;
      std::array<double, 9> xi{};
      std::array<double, 3> offset{};
      std::uint8_t touching = 0;
      bool opposed = false;
    };
    std::unordered_map<std::uint64_t, Moved> moved;
    for (std::size_t k = 0; k < nl.pairs(); ++k) {
      if (!h.touching[k]) continue;
      const std::uint32_t a = nl.first_[k], c = nl.second_[k];
      if (!which.count(a) && !which.count(c)) continue;
      for (int slot = 0; slot < 3; ++slot) {
        if (!(h.touching[k] & (1 << slot))) continue;
        const double* r = h.record(k, slot);
        const Vec3 point{r[0], r[1], r[2]};
        const long long na = newId(a, point), nc = newId(c, point);
        Moved& m = moved[ContactHistory::key(na, nc)];
        m.a = na;
        m.b = nc;
        m.opposed = dot(p.axis(a), p.axis(c)) < 0;  // daughters keep the parent's axis
        if (const double* spring = h.spring(k, slot)) std::copy_n(spring, 3, &m.xi[3 * slot]);
        m.offset[slot] = h.offset[3 * k + slot];
        m.touching |= static_cast<std::uint8_t>(h.touching[k] & (1 << slot));
      }
    }
    for (const auto& [key, m] : moved) h.handOver(m.a, m.b, m.xi.data(), m.offset.data(), m.touching, m.opposed);
  }
  std::unordered_map<long long, int> born;
  std::vector<NeighborList::Split> splits;
  for (std::size_t b = 0; b < breaks.size(); ++b) {
    splits.push_back({static_cast<std::uint32_t>(breaks[b].particle), static_cast<std::uint32_t>(split(sim, breaks[b], id1[b], id2[b]))});
    born[id1[b]] = born[id2[b]] = 1;
  }
  sim.particlesSplit(splits);
  updateSegments(p);
  // Contacts that exist only because a daughter was born (at its new cap, or a neighbour now
  // meeting a daughter in another slot) start force-free: their overlap at birth is an offset
  // that relaxes as the bodies part. Without it a split would double the contacts of a rod
  // pressed flat, and the stored elastic energy would throw the daughters apart.
  if (h.offset.size() == 3 * nl.pairs())
    for (std::size_t k = 0; k < nl.pairs(); ++k) {
      const std::uint32_t i = nl.first_[k], j = nl.second_[k];
      if (!born.count(p.id[i]) && !born.count(p.id[j])) continue;
      const ContactSlots cs =
          capsuleSlots(p.position(i), p.axis(i), p.half[i], p.radius[i], p.position(j), p.axis(j), p.half[j], p.radius[j]);
      for (int slot = 0; slot < 3; ++slot)
        if (cs.weight[slot] > 0 && cs.delta[slot] > 0 && !(h.touching[k] & (1 << slot))) {
          h.offset[3 * k + slot] = cs.delta[slot];
          h.markOffsetHeld(k);
        }
    }
}

std::size_t BreakageEffect::split(Simulation& sim, const Break& b, long long id1, long long id2) {
  Particles& p = sim.particles();
  const std::size_t i = b.particle;
  const double s = b.s;
  const double R = p.radius[i], L = p.length[i];
  const Vec3 c = p.position(i), a = p.axis(i), v = p.velocity(i), w = p.omega(i);
  const Quat q = p.orientation(i);
  const int mat = p.material[i];
  const double rho = density_[mat];
  const double L1 = s + L / 2, L2 = L / 2 - s;                       // tip-to-cut lengths
  const Vec3 c1 = c + (0.5 * (s - L / 2)) * a, c2 = c + (0.5 * (s + L / 2)) * a;
  const long long parent = p.id[i];
  const int gen = p.generation[i] + 1;
  const double m_parent = p.mass[i];
  // Daughter 2 appended, daughter 1 in the parent's place; both take the parent's rigid-body
  // velocity field and keep its radius, orientation and material.
  const std::size_t j = p.add(id2, mat, R, L2, rho, c2, q);
  p.setVelocity(j, v + cross(w, c2 - c));
  p.setOmega(j, w);
  p.parent_id[j] = parent;
  p.generation[j] = gen;
  {
    const CapsuleMass m1 = capsuleMass(R, L1, rho);
    p.x[i] = c1.x;
    p.y[i] = c1.y;
    p.z[i] = c1.z;
    p.length[i] = L1;
    p.half[i] = 0.5 * (L1 - 2 * R);
    p.mass[i] = m1.mass;
    p.inv_transverse[i] = 1.0 / m1.transverse;
    p.inv_axial[i] = p.half[i] == 0 ? p.inv_transverse[i] : 1.0 / m1.axial;
    p.id[i] = id1;
    p.parent_id[i] = parent;
    p.generation[i] = gen;
    p.setVelocity(i, v + cross(w, c1 - c));
    p.setOmega(i, w);
  }
  for (auto& wall : sim.walls()) wall->splitHistory(p, i, j);
  fines_mass_ += m_parent - p.mass[i] - p.mass[j];
  BreakEvent ev;
  ev.time = sim.time();
  ev.work = work_.work();
  ev.step = sim.step();
  ev.parent_id = parent;
  ev.daughter_1 = id1;
  ev.daughter_2 = id2;
  ev.generation = gen;
  ev.mode = b.mode;
  ev.planes_over = b.planes_over;
  ev.places_over = b.places_over;
  ev.parent_length = L;
  ev.parent_ar = L / (2 * R);
  ev.length_1 = L1;
  ev.length_2 = L2;
  ev.cut_fraction = L1 / L;
  ev.ar_1 = p.aspectRatio(i);
  ev.ar_2 = p.aspectRatio(j);
  ev.sigma = b.sigma;
  ev.tau = b.tau;
  ev.point = c + s * a;
  events_.push_back(ev);
  return j;
}

void BreakageEffect::sample(Simulation& sim) {
  // One row a step: breakage may start, or the run end, on a step the histograms sample anyway.
  if (histo_time_.rows() > 0 && histo_time_.column("time").back() == sim.time()) return;
  const Particles& p = sim.particles();
  const std::size_t C = opt_.histogram_edges.size() - 1;
  std::vector<double> row(C, 0.0);
  double m1 = 0, m2 = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double ar = p.aspectRatio(i);
    m1 += ar;
    m2 += ar * ar;
    const auto it = std::upper_bound(opt_.histogram_edges.begin(), opt_.histogram_edges.end(), ar);
    if (it != opt_.histogram_edges.begin() && it != opt_.histogram_edges.end())
      row[static_cast<std::size_t>(it - opt_.histogram_edges.begin() - 1)] += 1;
  }
  const double n = static_cast<double>(p.size()), mean = m1 / n;
  histo_time_.append({sim.time(), work_.work(), mean, std::sqrt(std::max(0.0, m2 / n - mean * mean)), n});
  counts_.insert(counts_.end(), row.begin(), row.end());
  fines_.append({sim.time(), work_.work(), initial_mass_ > 0 ? fines_mass_ / initial_mass_ : 0.0});
}

void BreakageEffect::write(const h5::Group& root) const {
  auto e = root.subgroup("events");
  e.attribute("breakage_enabled_time", enabled_time_);
  e.attribute("breakage_enabled_work", 0.0);
  e.attribute("note", std::string("one row per break; W counts from the start of breakage"));
  // The effect's own counters: what the break test covered (planes of tested particles).
  e.attribute("planes_evaluated", static_cast<double>(planes_evaluated_));
  e.attribute("planes_swept", static_cast<double>(planes_swept_));  // loads formed; the rest ruled out by a bound
  e.attribute("particle_steps_tested", static_cast<double>(particle_steps_));
  e.attribute("test_every", static_cast<double>(opt_.test_every));  // steps between break tests
  // Tests that the bound from the force kernels' sums could not settle, so that the particle's
  // contacts were listed (then bounded one by one, then its planes' loads formed).
  e.attribute("contacts_listed", static_cast<double>(contacts_listed_));
  auto col = [&](const char* name, const char* units, const char* what, auto get) {
    std::vector<double> v;
    for (const auto& x : events_) v.push_back(get(x));
    e.column(name, v, units, what);
  };
  auto icol = [&](const char* name, const char* what, auto get) {
    std::vector<long long> v;
    for (const auto& x : events_) v.push_back(get(x));
    e.column(name, v, "1", what);
  };
  col("time", "s", "", [](const BreakEvent& x) { return x.time; });
  col("work", "1", "dimensionless work W", [](const BreakEvent& x) { return x.work; });
  icol("step", "", [](const BreakEvent& x) { return x.step; });
  icol("parent_id", "", [](const BreakEvent& x) { return x.parent_id; });
  icol("daughter_id_1", "the daughter on the −axis side (keeps the parent's slot)", [](const BreakEvent& x) { return x.daughter_1; });
  icol("daughter_id_2", "", [](const BreakEvent& x) { return x.daughter_2; });
  icol("generation", "of the daughters (originals are 0)", [](const BreakEvent& x) { return x.generation; });
  col("parent_length", "m", "tip to tip", [](const BreakEvent& x) { return x.parent_length; });
  col("parent_ar", "1", "L/D", [](const BreakEvent& x) { return x.parent_ar; });
  col("daughter_length_1", "m", "tip to cut", [](const BreakEvent& x) { return x.length_1; });
  col("daughter_length_2", "m", "cut to tip", [](const BreakEvent& x) { return x.length_2; });
  col("daughter_ar_1", "1", "L/D of daughter 1, as the histograms classify it", [](const BreakEvent& x) { return x.ar_1; });
  col("daughter_ar_2", "1", "L/D of daughter 2", [](const BreakEvent& x) { return x.ar_2; });
  col("cut_fraction", "1", "daughter_length_1 / parent_length", [](const BreakEvent& x) { return x.cut_fraction; });
  col("x", "m", "centre of the breakage plane", [](const BreakEvent& x) { return x.point.x; });
  col("y", "m", "", [](const BreakEvent& x) { return x.point.y; });
  col("z", "m", "", [](const BreakEvent& x) { return x.point.z; });
  col("sigma_max", "Pa", "normal stress at the plane, Eq. 3", [](const BreakEvent& x) { return x.sigma; });
  col("tau_max", "Pa", "shear stress at the plane, Eq. 4", [](const BreakEvent& x) { return x.tau; });
  icol("mode", "1: tensile, 2: shear", [](const BreakEvent& x) { return x.mode; });
  icol("planes_over_strength", "the parent's planes over its tensile or shear strength at the break (section 3.2)",
       [](const BreakEvent& x) { return x.planes_over; });
  icol("places_over_strength", "runs of neighbouring planes among them: separate places over strength",
       [](const BreakEvent& x) { return x.places_over; });
  auto h = root.subgroup("histograms");
  histo_time_.write(h);
  h.column("edges", opt_.histogram_edges, "1", "aspect-ratio class edges");
  const std::size_t C = opt_.histogram_edges.size() - 1;
  h.matrix("counts", counts_, counts_.size() / std::max<std::size_t>(C, 1), C, "1", "particles per class (time x class)");
  fines_.write(root.subgroup("fines"));
  if (stress_) stress_->write(root.subgroup("particle_stress"));
}

void BreakageEffect::writeTimings(const h5::Group& tim) const {
  const BreakSteps& b = break_steps_;
  tim.attribute("break_tested_steps", static_cast<long long>(b.tested));
  tim.attribute("break_tested_steps_seconds", b.tested_time);
  tim.attribute("break_untested_steps", static_cast<long long>(b.untested));
  tim.attribute("break_untested_steps_seconds", b.untested_time);
  if (b.bothRan()) tim.attribute("break_tests_added", b.added());
}

void BreakageEffect::logTimings() const {
  const BreakSteps& b = break_steps_;
  if (!b.bothRan()) return;
  spdlog::info("break tests: {} steps tested, {:.3g} ms each; {} not, {:.3g} ms each: testing every {} steps adds {:.1f} % to "
               "a step of this run",
               b.tested, 1e3 * b.tested_time / b.tested, b.untested, 1e3 * b.untested_time / b.untested, opt_.test_every,
               100 * b.added());
}

void BreakageEffect::save(ArchiveWriter& a) const {
  a.put(break_steps_);  // (on_ is set again by the phase under way: Effect::enterPhase)
  a.put(events_);
  a.put(fines_mass_);
  a.put(initial_mass_);
  a.put(enabled_time_);
  a.put(next_id_);
  a.put(planes_evaluated_);
  a.put(particle_steps_);
  a.put(planes_swept_);
  a.put(contacts_listed_);
  histo_time_.save(a);
  a.put(counts_);
  fines_.save(a);
  if (stress_) stress_->save(a);  // (the same scene, so the same options, reads it back)
}

void BreakageEffect::load(ArchiveReader& a, const Simulation& sim) {
  a.get(break_steps_);
  a.get(events_);
  a.get(fines_mass_);
  a.get(initial_mass_);
  a.get(enabled_time_);
  a.get(next_id_);
  a.get(planes_evaluated_);
  a.get(particle_steps_);
  a.get(planes_swept_);
  a.get(contacts_listed_);
  histo_time_.load(a);
  a.get(counts_);
  fines_.load(a);
  if (stress_) stress_->load(a);
  updateSegments(sim.particles());  // the checkpoint's particles, loaded before the effects
}

}  // namespace needle::dem
