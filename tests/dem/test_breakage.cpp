// Breakage: internal loads equal from both sides and equal to beam theory in three-point
// bending, the analytic breaking load, and the hard cases (broken down to spheres, touching
// particles breaking together, breakage at a wall, daughters that must not explode,
// degenerate contacts), and no cost when breakage is off.
#include <catch2/catch.hpp>

#include <filesystem>
#include <numbers>
#include <random>

#include "dem/DemTestSupport.hpp"
#include "dem/breakage/Breakage.hpp"
#include "dem/contact/CapsuleContacts.hpp"

using namespace needle::dem;
using namespace needle::dem::test;

namespace {
constexpr double kPi = std::numbers::pi;

BreakageEffect& breakage(Simulation& sim) { return breakageOf(sim); }

// Chalk of Table 1 unless the strength is overridden; a rod of L = 80 mm, D = 10 mm on two
// rollers 60 mm apart, a third roller above mid-span pressing with the servo.
nlohmann::json threePointBending(double strength, double force, double rate) {
  const double R = 5e-3, Rr = 5e-3, S = 0.06;
  nlohmann::json j = {
      {"seed", 1},
      {"materials",
       {{{"name", "chalk"}, {"density", 1570}, {"young", 527.6e6}, {"poisson", 0.3}, {"tensile_strength", strength}},
        {{"name", "steel"}, {"young", 1e9}, {"poisson", 0.3}}}},
      {"interactions", {{{"between", {"chalk", "chalk"}}, {"friction", 0.624}, {"restitution", 0.95}},
                        {{"between", {"chalk", "steel"}}, {"friction", 0.4}, {"restitution", 0.9}}}},
      {"particles", {{{"material", "chalk"}, {"count", 1}, {"radius", R}, {"aspect_ratio", 8.0}, {"orientation", {1, 0, 0}},
                      {"region", {{"box", {{"min", {-0.04, -R, -R}}, {"max", {0.04, R, R}}}}}}}}},  // exactly on the rollers
      {"walls",
       {{{"name", "left"}, {"type", "cylinder"}, {"material", "steel"}, {"axis_point", {-S / 2, 0, -R - Rr}}, {"axis", {0, 1, 0}},
         {"radius", Rr}, {"inside", false}},
        {{"name", "right"}, {"type", "cylinder"}, {"material", "steel"}, {"axis_point", {S / 2, 0, -R - Rr}}, {"axis", {0, 1, 0}},
         {"radius", Rr}, {"inside", false}},
        {{"name", "loader"}, {"type", "cylinder"}, {"material", "steel"}, {"axis_point", {0, 0, R + Rr}}, {"axis", {0, 1, 0}},
         {"radius", Rr}, {"inside", false}}}},
      {"effects", {"friction", "contact_damping", "breakage"}},
      {"time_step", {{"fraction_of_rayleigh", 0.2}}},
      {"phases", {{{"name", "load"}, {"steps", 1}, {"breakage", true}}}}};
  (void)force;
  (void)rate;
  return j;
}

Simulation benchSim(double strength, long test_every = 1, nlohmann::json breakage = nlohmann::json::object()) {
  nlohmann::json j = threePointBending(strength, 0, 0);
  if (test_every != 1) breakage["test_every"] = test_every;
  if (!breakage.empty()) j["breakage"] = breakage;
  Simulation sim(makeScene(j), namedEffects());
  place(sim.particles(), 0, {0, 0, 0}, {1, 0, 0});
  restart(sim);
  breakageOf(sim).setOn(sim, true);
  return sim;
}
}  // namespace

TEST_CASE("internal loads are the same computed from either side of a plane", "[dem][breakage]") {
  std::mt19937_64 rng(9);
  std::normal_distribution<double> g;
  for (int trial = 0; trial < 50; ++trial) {
    RigidState st;
    st.centre = {g(rng), g(rng), g(rng)};
    st.axis = Vec3{g(rng), g(rng), g(rng)};
    st.axis = (1.0 / norm(st.axis)) * st.axis;
    st.omega = {3 * g(rng), 3 * g(rng), 3 * g(rng)};
    st.gravity = {0, 0, -9.81};
    st.radius = 1e-3;
    st.half = 9e-3;
    st.density = 1400;
    std::vector<AxialContact> contacts;
    for (int k = 0; k < 6; ++k) {
      const double s = st.half * (2 * std::uniform_real_distribution<double>(0, 1)(rng) - 1);
      Vec3 off{g(rng), g(rng), g(rng)};
      off = off - dot(off, st.axis) * st.axis;
      off = (st.radius / norm(off)) * off;
      contacts.push_back({st.centre + s * st.axis + off, {g(rng), g(rng), g(rng)}});
    }
    const auto planes = breakagePlanes(st.radius, st.half, st.radius);
    REQUIRE(planes.size() == 17);
    const auto plus = internalLoads(st, contacts, planes), minus = internalLoads(st, contacts, planes, true);
    for (std::size_t k = 0; k < planes.size(); ++k) {
      CHECK(norm(plus[k].force + minus[k].force) < 1e-12 * (1 + norm(plus[k].force)));
      CHECK(norm(plus[k].moment + minus[k].moment) < 1e-12 * (1 + norm(plus[k].moment)));
      CHECK(plus[k].sigma == Approx(minus[k].sigma).epsilon(1e-9).margin(1e-6));
      CHECK(std::isfinite(plus[k].sigma));
    }
  }
}

TEST_CASE("internal loads of a spinning, accelerating rod equal a slice-by-slice integration", "[dem][breakage]") {
  // Oracle: the piece beyond each plane cut into thin disks (radius R in the cylinder,
  // sqrt(R² − (ζ−h)²) in the cap), each a rigid disk moving with the particle; its force and its
  // moment about the plane centre are summed directly, with no piece inertia formula.
  std::mt19937_64 rng(21);
  std::normal_distribution<double> g;
  RigidState st{{1e-3, -2e-3, 5e-3}, Vec3{0.3, -0.5, 0.8}, {200, -350, 120}, {0, 0, -9.81}, 1e-3, 9e-3, 1400};
  st.axis = (1.0 / norm(st.axis)) * st.axis;
  Vec3 e1 = cross(st.axis, Vec3{1, 0, 0});
  e1 = (1.0 / norm(e1)) * e1;
  std::vector<AxialContact> contacts;
  for (int k = 0; k < 6; ++k) {
    const double s = (st.half + st.radius) * (2 * std::uniform_real_distribution<double>(0, 1)(rng) - 1);
    contacts.push_back({st.centre + s * st.axis + st.radius * e1, {0.01 * g(rng), 0.01 * g(rng), 0.01 * g(rng)}});
  }
  const auto planes = breakagePlanes(st.radius, st.half, st.radius);
  const auto L = internalLoads(st, contacts, planes);
  // The particle's motion, from its total force and torque with the whole-body inertia.
  const double R = st.radius, h = st.half, rho = st.density, pi = std::numbers::pi;
  const CapsuleMass whole = capsuleMass(R, 2 * (h + R), rho);
  Vec3 F = whole.mass * st.gravity, T;
  for (const auto& c : contacts) {
    F += c.force;
    T += cross(c.point - st.centre, c.force);
  }
  const Vec3 a = st.axis, w = st.omega;
  auto I = [&](double Ia, double It, const Vec3& v) { return It * v + (Ia - It) * dot(a, v) * a; };
  const Vec3 rhs = T - cross(w, I(whole.axial, whole.transverse, w));
  const Vec3 alpha = (1.0 / whole.transverse) * rhs + (1.0 / whole.axial - 1.0 / whole.transverse) * dot(a, rhs) * a;
  const Vec3 acc = (1.0 / whole.mass) * F;
  for (std::size_t k = 0; k < planes.size(); k += 4) {
    const double s = planes[k];
    const Vec3 P = st.centre + s * a;
    Vec3 Fi, Mi;  // inertia less weight of the piece: what the plane and the contacts provide
    const int n = 40000;
    const double top = h + R, dz = (top - s) / n;
    for (int q = 0; q < n; ++q) {
      const double z = s + (q + 0.5) * dz;
      const double r2 = z <= h ? R * R : R * R - (z - h) * (z - h);
      const double dm = rho * pi * r2 * dz;
      const Vec3 rz = z * a, az = acc + cross(alpha, rz) + cross(w, cross(w, rz));
      Fi += dm * (az - st.gravity);
      Mi += cross(rz - s * a, dm * (az - st.gravity)) + I(dm * r2 / 2, dm * r2 / 4, alpha) + cross(w, I(dm * r2 / 2, dm * r2 / 4, w));
    }
    Vec3 Fc, Mc;
    for (const auto& c : contacts)
      if (dot(c.point - st.centre, a) > s) {
        Fc += c.force;
        Mc += cross(c.point - P, c.force);
      }
    const Vec3 F_int = Fi - Fc, M_int = Mi - Mc;
    CHECK(norm(L[k].force - F_int) < 1e-6 * norm(F_int) + 1e-12);
    CHECK(norm(L[k].moment - M_int) < 1e-6 * norm(M_int) + 1e-15);
    CHECK(norm(M_int) > 1e-6);  // the inertial terms matter here: spinning at ~400 rad/s
  }
}

TEST_CASE("the break test picks the plane of largest stress ratio that the full loads give, and counts those over strength", "[dem][breakage]") {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g;
  BreakTestWork scratch;
  int breaking = 0, several_places = 0;
  for (int trial = 0; trial < 200; ++trial) {
    RigidState st{{g(rng), g(rng), g(rng)}, Vec3{0, 0, 1}, {g(rng), g(rng), g(rng)}, {0, 0, -9.81}, 1e-3, 9e-3, 1400};
    std::vector<AxialContact> contacts;
    for (int k = 0; k < 5; ++k)
      contacts.push_back({st.centre + Vec3{1e-3, 0, st.half * (2 * std::uniform_real_distribution<double>(0, 1)(rng) - 1)},
                          {g(rng), g(rng), g(rng)}});
    const auto planes = breakagePlanes(st.radius, st.half, st.radius);
    const double tensile = 2e6 * std::exp(2 * g(rng)), shear = 1.5e6 * std::exp(2 * g(rng));
    double r_max = 1.0;
    int at = -1, over = 0, places = 0;
    bool previous_over = false;
    const auto L = internalLoads(st, contacts, planes);
    for (std::size_t k = 0; k < L.size(); ++k) {
      const double r = std::max(L[k].sigma / tensile, L[k].tau / shear);
      if (r > r_max) r_max = r, at = static_cast<int>(k);
      over += r > 1;
      places += r > 1 && !previous_over;
      previous_over = r > 1;
    }
    const StrongestPlane best = strongestPlane(st, contacts, planes, tensile, shear, scratch);
    REQUIRE(best.plane == at);
    if (!best.bounded) {  // (a bound settles it before any plane is counted)
      CHECK(best.planes_over == over);
      CHECK(best.places_over == places);
      several_places += places > 1;
    }
    if (at < 0) continue;
    ++breaking;
    CHECK(best.ratio == Approx(r_max).epsilon(1e-12));
    CHECK(best.sigma == Approx(L[at].sigma).epsilon(1e-12));
    CHECK(best.tau == Approx(L[at].tau).epsilon(1e-12));
  }
  CHECK(breaking > 20);  // the strengths above make both outcomes common
  CHECK(breaking < 180);
  CHECK(several_places > 0);  // the counts of separate places over strength were exercised
}

namespace {
// A rod with random motion (spinning up to a few hundred rad/s) and random contacts, some
// beyond the range of planes and off the axis by up to R.
Vec3 unit(const Vec3& v) { return (1.0 / norm(v)) * v; }

RigidState randomRod(std::mt19937_64& rng, std::vector<AxialContact>& contacts) {
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> u(-1, 1);
  RigidState st{{g(rng), g(rng), g(rng)}, unit(Vec3{g(rng), g(rng), g(rng)}),
                200.0 * Vec3{g(rng), g(rng), g(rng)}, {0, 0, -9.81}, 1e-3, 9e-3, 1400};
  contacts.clear();
  const int n = 1 + static_cast<int>(std::uniform_int_distribution<int>(0, 9)(rng));
  for (int k = 0; k < n; ++k) {
    const Vec3 radial = unit(cross(st.axis, Vec3{g(rng), g(rng), g(rng)}));
    contacts.push_back({st.centre + (st.half + st.radius) * u(rng) * st.axis + st.radius * std::abs(u(rng)) * radial,
                        {g(rng), g(rng), g(rng)}});
  }
  return st;
}

// The largest σ or τ over the planes, from the contact-by-contact loads.
double peakStress(const RigidState& st, const std::vector<AxialContact>& contacts, const std::vector<double>& planes) {
  double peak = 0;
  for (const PlaneLoad& l : internalLoads(st, contacts, planes)) peak = std::max({peak, l.sigma, l.tau});
  return peak;
}

// The contacts summed by segment, as the force kernels sum them.
ContactSummary summed(const RigidState& st, const PlaneSegments& seg, const std::vector<AxialContact>& contacts) {
  ContactSummary sum;
  for (const AxialContact& c : contacts) sum.add(st, seg, c);
  return sum;
}

// The least strength, as a multiple of `peak` (to 1e-3, from 1 up), that a bound rules out.
template <class RulesOut>
double leastRuledOut(double peak, RulesOut rules_out) {
  double lo = 1, hi = 1e6;
  while (hi / lo > 1.001) {
    const double m = std::sqrt(lo * hi);
    (rules_out(m * peak) ? hi : lo) = m;
  }
  return hi;
}
}  // namespace

TEST_CASE("the break test's loads match the sorted sweep with contacts on, between and beyond the planes", "[dem][breakage]") {
  // strongestPlane puts the contacts in buckets between planes instead of sorting them; a
  // contact exactly on a plane belongs to the piece below it (internalLoads passes z > s).
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g;
  BreakTestWork buckets;
  std::vector<AxialContact> contacts;
  for (int trial = 0; trial < 500; ++trial) {
    RigidState st = randomRod(rng, contacts);
    const auto planes = breakagePlanes(st.radius, st.half, st.radius);
    if (trial % 2 == 0) {  // axis and centre exact, so that z_c = s_k holds in floating point
      st.centre = {0, 0, 0};
      st.axis = {0, 0, 1};
      for (std::size_t c = 0; c < contacts.size(); ++c)
        contacts[c].point = {1e-3 * g(rng), 0, planes[(c * 5 + trial) % planes.size()]};
    }
    const auto L = internalLoads(st, contacts, planes);
    double r_max = 0;
    int at = 0;
    for (std::size_t k = 0; k < L.size(); ++k) {
      const double r = std::max(L[k].sigma / 1e6, L[k].tau / 2e6);
      if (r > r_max) r_max = r, at = static_cast<int>(k);
    }
    // Strengths just under the peak: the test must find that plane and its stresses.
    const StrongestPlane best = strongestPlane(st, contacts, planes, 1e6 * r_max * (1 - 1e-6), 2e6 * r_max * (1 - 1e-6), buckets);
    REQUIRE(best.plane == at);
    CHECK(best.sigma == Approx(L[at].sigma).epsilon(1e-9));
    CHECK(best.tau == Approx(L[at].tau).epsilon(1e-9));
  }
}

TEST_CASE("the first stress bound by plane segments holds, and sees forces that cancel", "[dem][breakage]") {
  // ruledOut (the per-step pre-filter, from the contacts summed by the segments of the planes)
  // must never rule out a particle whose largest stress reaches the strength: contacts
  // anywhere, on planes, half a spacing from them (the segment boundaries), beyond the tips,
  // and in pairs of opposite forces (a rod squeezed in a bed). For the squeezed rods it must
  // also be tighter than the bound from the contacts one by one (strongestPlane's), which
  // cannot see their moments cancel: the strength each first rules out at, against the peak.
  std::mt19937_64 rng(21);
  std::normal_distribution<double> g;
  std::uniform_int_distribution<int> pick(0, 16);
  std::vector<AxialContact> contacts;
  BreakTestWork work;
  std::vector<double> gain;  // per squeezed rod: (segment bound) / (contact-by-contact bound)
  for (int trial = 0; trial < 2000; ++trial) {
    RigidState st = randomRod(rng, contacts);
    const auto planes = breakagePlanes(st.radius, st.half, st.radius);
    const PlaneSegments seg = planeSegments(st.radius, st.half, st.radius);
    REQUIRE(seg.count == 4);  // 17 planes in runs of 5, 5, 5 and 2
    const int kind = trial % 4;
    if (kind == 1) {  // on planes and on segment boundaries, axis exact
      st.centre = {0, 0, 0};
      st.axis = {0, 0, 1};
      for (std::size_t c = 0; c < contacts.size(); ++c) {
        const double s = planes[pick(rng)];
        contacts[c].point = {st.radius * (c % 2 ? 1.0 : -1.0), 0, c % 3 == 0 ? s + 0.5 * st.radius : s};
      }
    }
    if (kind >= 2) {  // squeezed: each contact force met by an opposite one nearby along the rod
      st.omega = 0.1 * st.omega;
      const std::size_t n = contacts.size();
      for (std::size_t c = 0; c < n; ++c) {
        AxialContact other = contacts[c];
        other.point = contacts[c].point + (kind == 2 ? 0.2 : 1.0) * st.radius * g(rng) * st.axis;
        other.force = -1.0 * contacts[c].force;
        contacts.push_back(other);
      }
    }
    const double peak = peakStress(st, contacts, planes);
    REQUIRE(peak > 0);
    const ContactSummary sum = summed(st, seg, contacts);
    INFO("trial " << trial << " kind " << kind);
    CHECK_FALSE(ruledOut(st, seg, sum, peak * (1 - 1e-6), peak * (1 - 1e-6)));  // it breaks: never ruled out
    if (kind >= 2) {
      // The least strength (as a multiple of the peak) that each bound rules out.
      const double by_segments = leastRuledOut(peak, [&](double s) { return ruledOut(st, seg, sum, s, s); });
      const double one_by_one =
          leastRuledOut(peak, [&](double s) { return strongestPlane(st, contacts, planes, s, s, work).bounded; });
      gain.push_back(by_segments / one_by_one);
    }
  }
  // A load the bound sees almost exactly: a rod at rest pulled along its axis by two forces ±F
  // at radius R (tension F and a bending moment R F between them, nothing inertial), one just
  // past the first plane of a segment (or just before its last plane), the other in another
  // segment. The peak is 5 F/(π R²); the bound takes R F for each force in its own segment
  // (2 R F, not R F: it cannot see the two cancel) and a force bound a little above F where a
  // force lies beyond the planes: 9.0-9.1 F/(π R²), 1.80-1.82 times the peak.
  for (int k = 0; k < 4; ++k)
    for (const bool beyond_side : {true, false}) {
      const RigidState st{{0, 0, 0}, {0, 0, 1}, {}, {}, 1e-3, 9e-3, 1400};
      const PlaneSegments seg = planeSegments(st.radius, st.half, st.radius);
      const auto planes = breakagePlanes(st.radius, st.half, st.radius);
      const double F = 2.0, eps = 1e-9 * st.radius;
      // Beyond side: just past segment k's first plane, pulling +z; the other in a lower
      // segment (or, for k = 0, beyond the planes of segment 3 and the pull reversed).
      const double z1 = beyond_side ? seg.firstPlane(k) + eps : seg.lastPlane(k) - eps;
      const double z2 = beyond_side ? (k > 0 ? seg.firstPlane(0) - 0.2e-3 : seg.last + 0.6e-3)
                                    : (k < 3 ? seg.last + 0.6e-3 : seg.firstPlane(0) - 0.2e-3);
      const double pull = (z1 > z2 ? 1.0 : -1.0) * F;
      const std::vector<AxialContact> pair{{{st.radius, 0, z1}, {0, 0, pull}}, {{st.radius, 0, z2}, {0, 0, -pull}}};
      const double peak = peakStress(st, pair, planes);
      const ContactSummary sum = summed(st, seg, pair);
      INFO("segment " << k << (beyond_side ? ", force past its first plane" : ", force before its last plane"));
      CHECK(peak == Approx(5 * F / (kPi * st.radius * st.radius)).epsilon(1e-6));  // N/A + (R F) R/I
      CHECK_FALSE(ruledOut(st, seg, sum, peak * (1 - 1e-6), 1e30));
      CHECK(ruledOut(st, seg, sum, peak * 1.83, 1e30));
    }
  std::sort(gain.begin(), gain.end());
  INFO("segment bound / contact-by-contact bound: median " << gain[gain.size() / 2] << ", largest " << gain.back());
  CHECK(gain[gain.size() / 2] < 0.5);  // measured: median 0.29, largest 0.83
  CHECK(gain[gain.size() * 9 / 10] < 1.0);
}

TEST_CASE("the first stress bound holds where the rod's inertia carries the load", "[dem][breakage]") {
  // Loads the contacts do not balance: a free rod spinning fast (centripetal tension and the
  // gyroscopic moment), a rod struck near one tip (the piece beyond the planes holds the force;
  // the rest is loaded by its own inertia alone), and a couple at the two tips (pure angular
  // acceleration). The bound takes each segment's inertial terms from the smaller side's piece
  // (pieceMoment); it must never rule out a rod whose largest stress reaches the strength, and
  // it must stay well below the bound with the whole particle's inertia on every plane.
  std::mt19937_64 rng(33);
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double> tightness;  // per rod: the least strength ruled out, over the peak stress
  for (int trial = 0; trial < 1500; ++trial) {
    const int kind = trial % 3;
    RigidState st{{g(rng), g(rng), g(rng)}, unit(Vec3{g(rng), g(rng), g(rng)}), (kind == 0 ? 2000.0 : 300.0) * Vec3{g(rng), g(rng), g(rng)},
                  {0, 0, -9.81}, 1e-3, 9e-3, 1400};
    std::vector<AxialContact> contacts;
    const double tip = st.half + st.radius * u(rng);  // beyond the last plane (h − R)
    const Vec3 radial = unit(cross(st.axis, Vec3{g(rng), g(rng), g(rng)}));
    if (kind == 1) contacts.push_back({st.centre + tip * st.axis + st.radius * radial, Vec3{g(rng), g(rng), g(rng)}});
    if (kind == 2) {
      const Vec3 f = cross(st.axis, Vec3{g(rng), g(rng), g(rng)});
      contacts.push_back({st.centre + tip * st.axis + st.radius * radial, f});
      contacts.push_back({st.centre - tip * st.axis - st.radius * radial, -1.0 * f});
    }
    const auto planes = breakagePlanes(st.radius, st.half, st.radius);
    const PlaneSegments seg = planeSegments(st.radius, st.half, st.radius);
    const double peak = peakStress(st, contacts, planes);
    REQUIRE(peak > 0);
    const ContactSummary sum = summed(st, seg, contacts);
    INFO("trial " << trial << " kind " << kind);
    CHECK_FALSE(ruledOut(st, seg, sum, peak * (1 - 1e-6), peak * (1 - 1e-6)));
    tightness.push_back(leastRuledOut(peak, [&](double s) { return ruledOut(st, seg, sum, s, s); }));
  }
  std::sort(tightness.begin(), tightness.end());
  INFO("bound / peak: median " << tightness[tightness.size() / 2] << ", 90th percentile " << tightness[tightness.size() * 9 / 10]);
  // Measured: median 33.7, 90th percentile 108; with the whole particle's inertia on every
  // plane (the bound before), 178 and 565. Loose either way: the bound adds the inertial terms'
  // norms, which cancel in part in the true loads (J α against (Ia − J) p2 in a precessing rod,
  // the piece's linear against its angular acceleration in a struck one), so a bound too small
  // by 3× still passes the check above here; what holds it is the argument at pieceMoment.
  CHECK(tightness[tightness.size() / 2] < 60);
  CHECK(tightness[tightness.size() * 9 / 10] < 200);
}

TEST_CASE("a rod loaded just above its strength breaks and just below does not", "[dem][breakage]") {
  // Sets the strength within 1e-9 of the largest stress: neither bound may rule the plane out.
  std::mt19937_64 rng(9);
  BreakTestWork scratch;
  std::vector<AxialContact> contacts;
  for (int trial = 0; trial < 300; ++trial) {
    const RigidState st = randomRod(rng, contacts);
    const auto planes = breakagePlanes(st.radius, st.half, st.radius);
    const auto L = internalLoads(st, contacts, planes);
    const bool by_tension = trial % 2 == 0;
    int at = 0;
    for (std::size_t k = 1; k < L.size(); ++k)
      if ((by_tension ? L[k].sigma > L[at].sigma : L[k].tau > L[at].tau)) at = static_cast<int>(k);
    const double peak = by_tension ? L[at].sigma : L[at].tau;
    REQUIRE(peak > 0);
    for (const double f : {1 - 1e-9, 1 + 1e-9}) {
      const double tensile = by_tension ? f * peak : 1e30, shear = by_tension ? 1e30 : f * peak;
      const StrongestPlane best = strongestPlane(st, contacts, planes, tensile, shear, scratch);
      CHECK(best.plane == (f < 1 ? at : -1));
      CHECK_FALSE((f < 1 && best.bounded));
      // Nor the pre-filter breakage runs on the force kernels' sums of the same contacts.
      const PlaneSegments g = planeSegments(st.radius, st.half, st.radius);
      if (f < 1) CHECK_FALSE(ruledOut(st, g, summed(st, g, contacts), tensile, shear));
    }
  }
}

TEST_CASE("pure tension: N equals the pull at every plane and nothing else", "[dem][breakage]") {
  RigidState st{{0, 0, 0}, {1, 0, 0}, {}, {}, 1e-3, 9e-3, 1400};
  const double F = 2.0;
  const std::vector<AxialContact> c = {{{-10e-3, 0, 0}, {-F, 0, 0}}, {{10e-3, 0, 0}, {F, 0, 0}}};
  for (const PlaneLoad& L : internalLoads(st, c, breakagePlanes(1e-3, 9e-3, 1e-3))) {
    CHECK(L.N == Approx(F).epsilon(1e-12));
    CHECK(L.V < 1e-12);
    CHECK(L.M < 1e-15);
    CHECK(L.sigma == Approx(F / (kPi * 1e-6)).epsilon(1e-12));
  }
}

TEST_CASE("three-point bending: bending moment and shear at every plane match beam theory", "[dem][breakage][oracle]") {
  Simulation sim = benchSim(1e12);  // too strong to break
  const double F = 10.0;
  sim.wall("loader")->setServo(F, 2e-3, {0, 0, -1});
  for (int s = 0; s < 60000; ++s) sim.advance();
  const Particles& p = sim.particles();
  REQUIRE(p.size() == 1);
  // The reactions where they act: beam theory with the supports at the measured contact points.
  const double load = sim.wall("loader")->force().z;  // the rod pushes the loader up
  REQUIRE(load == Approx(F).epsilon(0.01));
  double xl = 0, xr = 0;
  for (const auto& w : sim.wallContactRecord()) {
    if (w.point.x < -0.01) xl = w.point.x;
    if (w.point.x > 0.01) xr = w.point.x;
  }
  const double half_span = 0.5 * (xr - xl);
  CHECK(half_span == Approx(0.03).epsilon(0.01));
  const auto L = breakage(sim).loads(sim, 0);
  REQUIRE(L.size() == 13);  // spacing R over the 60 mm where both daughters would be >= a sphere
  for (const PlaneLoad& pl : L) {
    const double x = p.x[0] + pl.s;
    const double M = 0.5 * load * (half_span - std::abs(x - 0.5 * (xl + xr)));
    INFO("plane at x = " << x << ": M " << pl.M << " vs " << M << ", V " << pl.V << " vs " << load / 2);
    CHECK(pl.M == Approx(M).margin(0.01 * 0.5 * load * half_span));  // 1 % of the largest moment
    if (std::abs(x) > 1e-3) CHECK(pl.V == Approx(load / 2).epsilon(0.01));
    CHECK(std::abs(pl.N) < 0.01 * load);
  }
}

TEST_CASE("three-point bending: the stress record's largest stress is beam theory's at mid-span", "[dem][breakage][oracle]") {
  const double R = 5e-3, reference = 1e6, F = 10.0;
  Simulation sim = benchSim(1e12, 4, {{"stress_every", 400}, {"stress_reference", reference}, {"stress_edges", {0, 0.5, 1, 2}}});
  sim.wall("loader")->setServo(F, 2e-3, {0, 0, -1});
  for (int s = 0; s < 60000; ++s) sim.advance();
  const double load = sim.wall("loader")->force().z;
  double xl = 0, xr = 0;
  for (const auto& w : sim.wallContactRecord()) {
    if (w.point.x < -0.01) xl = w.point.x;
    if (w.point.x > 0.01) xr = w.point.x;
  }
  const auto file = std::filesystem::temp_directory_path() / "needle-stress-record.h5";
  {
    needle::h5::Writer w(file);
    breakage(sim).write(w.root());
    w.commit();
  }
  REQUIRE(breakage(sim).stressRecord().has_value());
  // M = F S / 4 at mid-span, σ = M R / I = F S / (π R³) with S = xr − xl (the scene has no
  // gravity; the rod's inertia and the roller contacts' spread are left to the tolerance).
  const double sigma = load * (xr - xl) / (kPi * R * R * R);
  const needle::h5::Reader f(file);
  const std::vector<double> max_ratio = f.doubles("/particle_stress/max_ratio");
  CHECK(f.matrix("/particle_stress/counts").cols == 3);
  REQUIRE(max_ratio.size() == 60000 / 400);
  INFO("recorded " << max_ratio.back() * reference << " Pa, beam theory " << sigma << " Pa");
  CHECK(max_ratio.back() * reference == Approx(sigma).epsilon(0.005));
}

TEST_CASE("the stress record refuses an interval that is not a multiple of the break test's", "[dem][breakage]") {
  nlohmann::json j = threePointBending(1e6, 0, 0);
  j["breakage"] = {{"test_every", 8}, {"stress_every", 12}};
  CHECK_THROWS_WITH(Simulation(makeScene(j), namedEffects()), Catch::Contains("stress_every") && Catch::Contains("multiple of test_every"));
  j["breakage"] = {{"stress_reference", 1e6}};
  CHECK_THROWS_WITH(Simulation(makeScene(j), namedEffects()), Catch::Contains("need stress_every"));
}

TEST_CASE("three-point bending: it breaks at mid-span at the analytic breaking load", "[dem][breakage][oracle]") {
  const double sigma_t = 3.99e6, R = 5e-3;  // chalk, Table 1
  Simulation sim = benchSim(sigma_t);
  sim.wall("loader")->setVelocity({0, 0, -2e-3});  // a slowly rising load
  double load_at_break = 0, half_span = 0;
  for (int s = 0; s < 400000 && breakage(sim).events().empty(); ++s) {
    const double load = sim.wall("loader")->force().z;
    double xl = 0, xr = 0;
    for (const auto& w : sim.wallContactRecord()) {
      if (w.point.x < -0.01) xl = w.point.x;
      if (w.point.x > 0.01) xr = w.point.x;
    }
    sim.advance();
    load_at_break = load;
    if (xr > xl) half_span = 0.5 * (xr - xl);
  }
  const auto& ev = breakage(sim).events();
  REQUIRE(ev.size() == 1);
  // M = F S / 4 at mid-span, σ = M R / I = F S / (π R³): F = σ_t π R³ / S.
  const double F_break = sigma_t * kPi * R * R * R / (2 * half_span);
  INFO("load at break " << load_at_break << " N, analytic " << F_break << " N");
  CHECK(load_at_break == Approx(F_break).epsilon(0.02));
  CHECK(ev[0].cut_fraction == Approx(0.5).margin(1e-12));
  CHECK(ev[0].mode == 1);
  CHECK(sim.particles().size() == 2);
  CHECK(breakage(sim).finesMass() == Approx(1570 * 2.0 / 3.0 * kPi * R * R * R).epsilon(1e-9));
}

// Recording the contacts changes no force, so a run tested every k steps follows the run
// tested every step bit for bit until that one breaks; under a rising load it then breaks at
// the first tested step from there on.
TEST_CASE("tested every k steps, a rod breaks at the first tested step after the every-step run's break", "[dem][breakage]") {
  const double sigma_t = 3.99e6;
  for (const long k : {5L, 9L}) {  // (the every-step run breaks at step 6996: 4 and 6 steps late)
    Simulation every = benchSim(sigma_t), sparse = benchSim(sigma_t, k);
    for (Simulation* s : {&every, &sparse}) s->wall("loader")->setVelocity({0, 0, -2e-3});
    const long start = sparse.step();
    bool same = true;
    while (breakage(every).events().empty() && every.step() < 400000) {
      every.advance();
      sparse.advance();
      if (breakage(every).events().empty()) same = same && every.particles().x == sparse.particles().x &&
                                                   every.particles().vz == sparse.particles().vz;
      CHECK(sparse.recordingContacts() == (sparse.step() % k == 0));
    }
    REQUIRE(breakage(every).events().size() == 1);
    CHECK(same);
    const long broke = breakage(every).events()[0].step;
    CHECK(broke == every.step());
    while (breakage(sparse).events().empty() && sparse.step() < broke + 10 * k) sparse.advance();
    REQUIRE(breakage(sparse).events().size() == 1);
    INFO("every step: broke at step " << broke << "; every " << k << ": at " << breakage(sparse).events()[0].step);
    CHECK(breakage(sparse).events()[0].step == (broke + k - 1) / k * k);
    CHECK(breakage(sparse).events()[0].cut_fraction == Approx(0.5).margin(1e-12));
    // The step timings keep the tested steps apart (BreakSteps): one step in k.
    const BreakSteps& steps = breakage(sparse).breakSteps();
    CHECK(steps.tested + steps.untested == sparse.step() - start);
    CHECK(steps.tested == sparse.step() / k - start / k);
  }
}

TEST_CASE("a particle broken again and again ends as spheres and short rods", "[dem][breakage]") {
  Props m;
  nlohmann::json j = sceneJson(m, 1e-3, 16.0, 1, {"breakage"});
  j["materials"][0]["tensile_strength"] = 1e5;
  Simulation sim(makeScene(j), namedEffects());
  breakageOf(sim).setOn(sim, true);
  BreakageEffect& b = breakage(sim);
  for (int round = 0; round < 10; ++round) {
    std::vector<BreakageEffect::Break> breaks;
    for (std::size_t i = 0; i < sim.particles().size(); ++i) {
      const auto planes = breakagePlanes(1e-3, sim.particles().half[i], 1e-3);
      if (!planes.empty()) breaks.push_back({i, planes[planes.size() / 2], 0, 0, 1});
    }
    if (breaks.empty()) break;
    b.applyBreaks(sim, breaks);
  }
  const Particles& p = sim.particles();
  double length = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    length += p.length[i];
    CHECK(p.aspectRatio(i) >= 1.0 - 1e-12);
    CHECK(p.aspectRatio(i) < 2.0 + 1e-12);
    CHECK(std::isfinite(p.x[i]));
  }
  CHECK(length == Approx(32e-3).epsilon(1e-12));  // tip-to-cut lengths add up
  CHECK(p.size() == 16);
  CHECK(b.events().size() == 15);
  sim.advance();  // and the scene still runs
}

TEST_CASE("touching rods that break in the same step hand their contact to the right daughters", "[dem][breakage]") {
  Props m;
  nlohmann::json j = sceneJson(m, 1e-3, 10.0, 2, {"friction", "contact_damping", "breakage"}, nlohmann::json::array(), 0.05);
  j["materials"][0]["tensile_strength"] = 1e12;
  Simulation sim(makeScene(j), namedEffects());
  // Crossing rods touching at x = 5 mm on rod 0 and sliding past each other (friction builds a spring).
  place(sim.particles(), 0, {0, 0, 0}, {1, 0, 0}, {0, 0.01, 0});
  place(sim.particles(), 1, {5e-3, 0, 2e-3 - 2e-6}, {0, 1, 0});
  restart(sim);
  breakageOf(sim).setOn(sim, true);
  for (int s = 0; s < 20; ++s) sim.advance();
  REQUIRE(sim.pairContacts() == 1);
  const NeighborList& nl = sim.neighbors();
  double spring = 0;
  for (std::size_t k = 0; k < nl.pairs(); ++k) spring = std::max(spring, norm(Vec3{nl.history().spring(k, 0)[0], nl.history().spring(k, 0)[1], nl.history().spring(k, 0)[2]}));
  REQUIRE(spring > 0);
  const long long id0 = sim.particles().id[0], id1 = sim.particles().id[1];
  breakage(sim).applyBreaks(sim, {{0, 0.0, 0, 0, 1}, {1, -1e-3, 0, 0, 1}});  // rod 0 at its centre, rod 1 off-centre
  const Particles& p = sim.particles();
  REQUIRE(p.size() == 4);
  // The contact (x = 5 mm on rod 0, y = 0 on rod 1) lies on rod 0's +x daughter and rod 1's +y daughter.
  std::size_t a = 99, b2 = 99;
  for (std::size_t i = 0; i < 4; ++i) {
    if (p.parent_id[i] == id0 && p.x[i] > 0) a = i;
    if (p.parent_id[i] == id1 && p.y[i] > 0) b2 = i;
  }
  REQUIRE(a < 4);
  REQUIRE(b2 < 4);
  double handed = 0;
  for (std::size_t k = 0; k < nl.pairs(); ++k)
    if ((nl.first_[k] == a && nl.second_[k] == b2) || (nl.first_[k] == b2 && nl.second_[k] == a))
      handed = norm(Vec3{nl.history().spring(k, 0)[0], nl.history().spring(k, 0)[1], nl.history().spring(k, 0)[2]});
  CHECK(handed == Approx(spring).epsilon(1e-12));
}

// A contact handed to the daughter appended at the end changes the pair's order when the parent
// was the pair's first particle: the daughter is its second. The spring is the first's tangential
// displacement relative to the second, so it must change sign with the order; kept as it was,
// the friction force on the neighbour reverses at the split. A contact that goes to the daughter
// in the parent's place, or to a daughter of the pair's second particle, keeps the order and its
// spring as it was.
TEST_CASE("a contact handed to a daughter keeps its force and torque on the unbroken rod", "[dem][breakage]") {
  Props m;
  nlohmann::json j = sceneJson(m, 1e-3, 10.0, 2, {"friction", "contact_damping", "breakage"}, nlohmann::json::array(), 0.05);
  j["materials"][0]["tensile_strength"] = 1e12;
  struct Case {
    const char* name;
    int lie;         // 0: crossing; 1: parallel, axes the same way; -1: opposite ways
    std::size_t rod; // the rod that breaks
    double cut;      // where (along its axis, from its centre)
  };
  const Case cases[] = {
      {"crossing; rod 0's appended daughter takes it (the pair turns round)", 0, 0, -3e-3},
      {"crossing; rod 0's daughter in its place takes it (the same order)", 0, 0, 8e-3},
      {"crossing; rod 1's appended daughter takes it (the same order)", 0, 1, -3e-3},
      {"parallel; rod 0's appended daughter takes it (the pair turns round)", 1, 0, -3e-3},
      {"parallel; rod 1's daughter in its place takes it (the same order)", 1, 1, 3e-3},
      {"antiparallel; rod 0's appended daughter takes it (the pair turns round)", -1, 0, -3e-3},
      {"antiparallel; rod 1's appended daughter takes it (the same order)", -1, 1, -3e-3},
  };
  for (const Case& c : cases) {
    DYNAMIC_SECTION(c.name) {
      const bool parallel = c.lie != 0;
      Simulation sim(makeScene(j), namedEffects());
      // Rod 1 lies on rod 0's +x half and slides along y (crossing) or x (parallel; the end
      // contacts at x = 2 and 10 mm lie wholly on one daughter of either rod). Rod 1 turns about
      // z, so that its two end springs differ.
      place(sim.particles(), 0, {0, 0, 0}, {1, 0, 0}, parallel ? Vec3{0.01, 0, 0} : Vec3{0, 0.01, 0});
      place(sim.particles(), 1, {parallel ? 12e-3 : 5e-3, 0, 2e-3 - 2e-6}, parallel ? Vec3{1.0 * c.lie, 0, 0} : Vec3{0, 1, 0}, {},
            {0, 0, 2.0});
      restart(sim);
      breakageOf(sim).setOn(sim, true);
      for (int s = 0; s < 20; ++s) sim.advance();
      REQUIRE(sim.pairContacts() == 1);
      const Particles& p = sim.particles();
      const std::size_t u = 1 - c.rod;  // the unbroken rod
      const Vec3 before{p.fx[u], p.fy[u], p.fz[u]}, turn_before{p.tx[u], p.ty[u], p.tz[u]};
      const Vec3 along = parallel ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
      REQUIRE(std::abs(dot(before, along)) > 0.05 * norm(before));  // friction (spring and damping) a sizeable part
      breakageOf(sim).applyBreaks(sim, {{c.rod, c.cut, 0, 0, 1}});
      REQUIRE(p.size() == 3);
      sim.computeForces();
      REQUIRE(sim.pairContacts() == 1);  // the contact is on one daughter; no other is born
      const Vec3 after{p.fx[u], p.fy[u], p.fz[u]}, turn_after{p.tx[u], p.ty[u], p.tz[u]};
      CHECK(norm(after - before) < 0.02 * norm(before));
      CHECK(norm(turn_after - turn_before) < 0.02 * norm(turn_before));
    }
  }
}

TEST_CASE("breaking against a wall keeps each end's wall history with its daughter", "[dem][breakage]") {
  Props m;
  nlohmann::json j = sceneJson(m, 1e-3, 10.0, 1, {"gravity", "friction", "contact_damping", "breakage"},
                               {plane("floor", {0, 0, 0}, {0, 0, 1})}, 0.05);
  j["materials"][0]["tensile_strength"] = 1e12;
  Simulation sim(makeScene(j), namedEffects());
  place(sim.particles(), 0, {0, 0, 1e-3 - 1e-6}, {1, 0, 0}, {0.01, 0, 0});
  restart(sim);
  breakageOf(sim).setOn(sim, true);
  for (int s = 0; s < 50; ++s) sim.advance();
  REQUIRE(sim.wallContacts() == 2);
  const double fz_before = sim.particles().fz[0];
  breakage(sim).applyBreaks(sim, {{0, 0.0, 0, 0, 1}});
  sim.computeForces();
  const Particles& p = sim.particles();
  // Each daughter keeps its outer end's floor contact; its new cap, born on the floor, pushes
  // only once pressed further: the floor carries the two daughters as it carried the parent.
  CHECK(sim.wallContacts() == 2);  // the new caps touch the floor but do not push yet
  CHECK(p.fz[0] + p.fz[1] == Approx(fz_before).epsilon(0.02));
  CHECK(std::abs(p.vx[0] - p.vx[1]) < 1e-6);
}

// Elastic energy in the pair contacts, (8/15) Y* sqrt(R*) d^(5/2) per contact and its weight
// (the integral of the Hertz force), counting only the overlap beyond a contact's birth offset.
double elasticEnergy(const Simulation& sim, const Props& m) {
  const Particles& p = sim.particles();
  const NeighborList& nl = sim.neighbors();
  const double Ystar = m.young / (2 * (1 - m.poisson * m.poisson));
  double U = 0;
  for (std::size_t k = 0; k < nl.pairs(); ++k) {
    const std::uint32_t i = nl.first_[k], j = nl.second_[k];
    const ContactSlots cs = capsuleSlots(p.position(i), p.axis(i), p.half[i], p.radius[i], p.position(j), p.axis(j), p.half[j], p.radius[j]);
    const double Rs = p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]);
    for (int slot = 0; slot < 3; ++slot) {
      const double d = cs.delta[slot] - nl.history().offset[3 * k + slot];
      if (cs.weight[slot] > 0 && d > 0) U += cs.weight[slot] * 8.0 / 15.0 * Ystar * std::sqrt(Rs) * std::pow(d, 2.5);
    }
  }
  return U;
}

TEST_CASE("daughters born overlapping a neighbour or each other gain no energy", "[dem][breakage]") {
  Props m;
  m.friction = 0;  // frictionless: the energy is kinetic plus Hertz elastic, nothing else
  nlohmann::json j = sceneJson(m, 1e-3, 10.0, 3, {"friction", "contact_damping", "breakage"}, nlohmann::json::array(), 0.02);
  j["materials"][0]["tensile_strength"] = 1e12;
  Simulation sim(makeScene(j), namedEffects());
  const double R = 1e-3, delta = 0.02 * R;
  // A along x; C beside A, parallel, shifted along it (the new caps of A's daughters meet C);
  // B across A on top, 0.5 R from where A will be cut.
  place(sim.particles(), 0, {0, 0, 0}, {1, 0, 0});
  place(sim.particles(), 1, {3 * R, 2 * R - delta, 0}, {1, 0, 0});
  place(sim.particles(), 2, {0.5 * R, 0, 2 * R - delta}, {0, 1, 0});
  restart(sim);
  breakageOf(sim).setOn(sim, true);
  const double E0 = sim.kineticEnergy() + elasticEnergy(sim, m);
  REQUIRE(E0 > 0);
  breakage(sim).applyBreaks(sim, {{0, 0.0, 0, 0, 1}});
  sim.computeForces();
  const double E1 = sim.kineticEnergy() + elasticEnergy(sim, m);
  CHECK(E1 <= E0 * (1 + 1e-12));  // the split itself creates no energy
  double worst = 0, vmax = 0, mmin = INFINITY;
  for (std::size_t i = 0; i < sim.particles().size(); ++i) mmin = std::min(mmin, sim.particles().mass[i]);
  for (int s = 0; s < 20000; ++s) {
    sim.advance();
    worst = std::max(worst, sim.kineticEnergy() + elasticEnergy(sim, m));
    for (std::size_t i = 0; i < sim.particles().size(); ++i) vmax = std::max(vmax, norm(sim.particles().velocity(i)));
  }
  INFO("energy before " << E0 << " J, largest after " << worst << " J; fastest " << vmax << " m/s");
  CHECK(worst <= E0 * 1.01);  // damped contacts lose energy; the split added none
  CHECK(vmax <= std::sqrt(2 * E0 / mmin));  // no fragment faster than all the energy could make it
}

TEST_CASE("degenerate contacts give finite stresses", "[dem][breakage]") {
  RigidState st{{0, 0, 0}, {0, 0, 1}, {0, 0, 0}, {0, 0, -9.81}, 1e-3, 4e-3, 1000};
  const auto planes = breakagePlanes(1e-3, 4e-3, 1e-3);
  // A contact exactly at a plane, one on the axis, a zero force, a huge one.
  const std::vector<AxialContact> c = {{{0, 0, planes[1]}, {1, 0, 0}}, {{0, 0, 0}, {0, 0, 0}}, {{0, 0, 3e-3}, {0, 1e9, 0}}};
  for (const PlaneLoad& L : internalLoads(st, c, planes)) {
    CHECK(std::isfinite(L.sigma));
    CHECK(std::isfinite(L.tau));
  }
  CHECK(breakagePlanes(1e-3, 0.5e-3, 1e-3).empty());  // AR 1.25: cannot give two daughters >= a sphere
}

TEST_CASE("without breakage no loads are computed and no contacts recorded", "[dem][breakage][effects]") {
  Props m;
  Simulation off(makeScene(sceneJson(m, 1e-3, 10.0, 20, {"gravity"})), namedEffects());
  CHECK(off.effects().empty());
  CHECK_FALSE(off.kernel().record);
  nlohmann::json j = sceneJson(m, 1e-3, 10.0, 20, {"gravity", "breakage"});
  j["materials"][0]["tensile_strength"] = 1e5;
  Simulation named(makeScene(j), namedEffects());
  for (int s = 0; s < 100; ++s) named.advance();  // a phase without breakage
  CHECK(breakage(named).planesEvaluated() == 0);
  CHECK_FALSE(named.kernel().record);
  CHECK(named.neighbors().history().records.empty());
  breakageOf(named).setOn(named, true);
  named.advance();
  CHECK(breakage(named).planesEvaluated() == 20 * 17);
}
