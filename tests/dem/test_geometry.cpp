// Geometry: closest points of segments in every configuration, capsule mass and inertia in
// their limits, closest points on triangles, STL in both formats, the rotation of a step and
// the vectorised Verlet halves.
#include <catch2/catch.hpp>

#include <Eigen/Geometry>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>

#include "common/errors/InputError.hpp"
#include "dem/geometry/SegmentDistance.hpp"
#include "dem/geometry/TriangleDistance.hpp"
#include "dem/particles/Particles.hpp"
#include "dem/sim/VelocityVerlet.hpp"
#include "dem/walls/MeshWall.hpp"
#include "dem/walls/PrimitiveWalls.hpp"
#include "dem/walls/Stl.hpp"

using namespace needle;
using namespace needle::dem;

namespace {
// Brute force over a fine sampling of both segments (the oracle).
double sampledDistance(const Vec3& c1, const Vec3& a1, double h1, const Vec3& c2, const Vec3& a2, double h2) {
  double best = INFINITY;
  const int n = 400;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) {
      const double s = h1 * (2.0 * i / n - 1), t = h2 * (2.0 * j / n - 1);
      best = std::min(best, norm((c1 + s * a1) - (c2 + t * a2)));
    }
  return best;
}
}  // namespace

TEST_CASE("closest points of two segments", "[dem][geometry]") {
  const Vec3 ex{1, 0, 0}, ey{0, 1, 0}, ez{0, 0, 1};
  SECTION("crossing") {
    const auto r = closestPoints({0, 0, 0}, ex, 1, {0.3, 0, 0.5}, ey, 1);
    CHECK(r.s == Approx(0.3));
    CHECK(r.t == Approx(0.0).margin(1e-15));
    CHECK(norm(r.p1 - r.p2) == Approx(0.5));
  }
  SECTION("parallel and overlapping: the middle of the overlap") {
    const auto r = closestPoints({0, 0, 0}, ex, 1, {1.2, 0.1, 0}, ex, 1);  // overlap x in [0.2, 1]
    CHECK(norm(r.p1 - r.p2) == Approx(0.1));
    CHECK(r.p1.x == Approx(0.6));
    const auto anti = closestPoints({0, 0, 0}, ex, 1, {1.2, 0.1, 0}, -1.0 * ex, 1);
    CHECK(anti.p1.x == Approx(0.6));
  }
  SECTION("parallel and apart along the axis: end to end") {
    const auto r = closestPoints({0, 0, 0}, ex, 1, {3, 0, 0}, ex, 1);
    CHECK(norm(r.p1 - r.p2) == Approx(1.0));
    CHECK(r.p1.x == Approx(1.0));
  }
  SECTION("coincident") {
    const auto r = closestPoints({0, 0, 0}, ex, 1, {0, 0, 0}, ex, 1);
    CHECK(norm(r.p1 - r.p2) == Approx(0.0).margin(1e-15));
  }
  SECTION("zero length (spheres) and a point against a segment") {
    const auto r = closestPoints({0, 0, 0}, ez, 0, {2, 0, 0}, ez, 0);
    CHECK(norm(r.p1 - r.p2) == Approx(2.0));
    const auto q = closestPoints({0.5, 1, 0}, ez, 0, {0, 0, 0}, ex, 1);
    CHECK(q.t == Approx(0.5));
    CHECK(norm(q.p1 - q.p2) == Approx(1.0));
  }
  SECTION("random pairs against a sampled brute force") {
    std::mt19937_64 rng(3);
    std::normal_distribution<double> g;
    for (int k = 0; k < 200; ++k) {
      Vec3 a1{g(rng), g(rng), g(rng)}, a2{g(rng), g(rng), g(rng)};
      a1 = (1.0 / norm(a1)) * a1;
      a2 = (1.0 / norm(a2)) * a2;
      if (k % 10 == 0) a2 = a1;  // some exactly parallel
      const Vec3 c1{g(rng), g(rng), g(rng)}, c2{g(rng), g(rng), g(rng)};
      const double h1 = std::abs(g(rng)), h2 = k % 7 == 0 ? 0.0 : std::abs(g(rng));
      const auto r = closestPoints(c1, a1, h1, c2, a2, h2);
      // Exact minimum <= any sample, and the sampling is fine enough to be within 1e-2 of it.
      const double d = norm(r.p1 - r.p2), sampled = sampledDistance(c1, a1, h1, c2, a2, h2);
      CHECK(d <= sampled + 1e-12);
      CHECK(d >= sampled - 2e-2 * (h1 + h2 + 1e-9));
    }
  }
}

TEST_CASE("capsule mass and inertia", "[dem][geometry]") {
  const double R = 1e-3, rho = 1000, pi = std::numbers::pi;
  const CapsuleMass sphere = capsuleMass(R, 2 * R, rho);
  CHECK(sphere.mass == Approx(rho * 4.0 / 3.0 * pi * R * R * R));
  CHECK(sphere.axial == Approx(0.4 * sphere.mass * R * R));
  CHECK(sphere.transverse == Approx(0.4 * sphere.mass * R * R));
  // A long rod tends to a slender cylinder: I_t -> m L^2 / 12.
  const double L = 2000 * R;
  const CapsuleMass rod = capsuleMass(R, L, rho);
  CHECK(rod.transverse == Approx(rod.mass * L * L / 12).epsilon(2e-3));
  CHECK(rod.axial == Approx(rod.mass * R * R / 2).epsilon(2e-3));
  // AR 10: the volume of the capsule, πR²(L − 2R) + 4/3 πR³.
  const CapsuleMass ar10 = capsuleMass(R, 20 * R, rho);
  CHECK(ar10.volume == Approx(pi * R * R * 18 * R + 4.0 / 3.0 * pi * R * R * R));
}

TEST_CASE("closest point on a triangle by Voronoi regions", "[dem][geometry]") {
  const Vec3 a{0, 0, 0}, b{1, 0, 0}, c{0, 1, 0};
  auto q = closestOnTriangle({0.2, 0.2, 1}, a, b, c);
  CHECK(q.interior);
  CHECK(norm(q.point - Vec3{0.2, 0.2, 0}) < 1e-15);
  q = closestOnTriangle({0.5, -1, 0.3}, a, b, c);
  CHECK_FALSE(q.interior);
  CHECK(norm(q.point - Vec3{0.5, 0, 0}) < 1e-15);
  q = closestOnTriangle({-1, -1, 0}, a, b, c);
  CHECK(norm(q.point - a) < 1e-15);
  q = closestOnTriangle({1, 1, 0}, a, b, c);
  CHECK(norm(q.point - Vec3{0.5, 0.5, 0}) < 1e-15);
}

TEST_CASE("STL meshes in ASCII and binary", "[dem][geometry]") {
  const auto dir = std::filesystem::temp_directory_path() / "needle-stl";
  std::filesystem::create_directories(dir);
  const std::vector<Triangle> tris = {{Vec3{0, 0, 0}, Vec3{1, 0, 0}, Vec3{0, 1, 0}}, {Vec3{1, 0, 0}, Vec3{1, 1, 0}, Vec3{0, 1, 0}}};
  writeStlAscii(dir / "a.stl", tris);
  const auto back = readStl(dir / "a.stl");
  REQUIRE(back.size() == 2);
  CHECK(norm(back[1][1] - Vec3{1, 1, 0}) == 0.0);
  {  // binary: 80-byte header, count, 50 bytes per facet
    std::ofstream out(dir / "b.stl", std::ios::binary);
    char header[80] = "binary";
    out.write(header, 80);
    const std::uint32_t n = 2;
    out.write(reinterpret_cast<const char*>(&n), 4);
    for (const auto& t : tris) {
      float f[12] = {0, 0, 1};
      for (int v = 0; v < 3; ++v) {
        f[3 + 3 * v] = static_cast<float>(t[v].x);
        f[4 + 3 * v] = static_cast<float>(t[v].y);
        f[5 + 3 * v] = static_cast<float>(t[v].z);
      }
      out.write(reinterpret_cast<const char*>(f), 48);
      const std::uint16_t attr = 0;
      out.write(reinterpret_cast<const char*>(&attr), 2);
    }
  }
  const auto bin = readStl(dir / "b.stl");
  REQUIRE(bin.size() == 2);
  CHECK(norm(bin[0][2] - Vec3{0, 1, 0}) == 0.0);
  std::ofstream(dir / "bad.stl") << "not an stl";
  CHECK_THROWS_WITH(readStl(dir / "bad.stl"), Catch::Contains("bad.stl") && Catch::Contains("STL"));
  CHECK_THROWS_WITH(readStl(dir / "none.stl"), Catch::Contains("none.stl: STL file not found"));
}

namespace {
// The 12 faces of the cube |x|,|y|,|z| <= a.
std::vector<Triangle> cube(double a) {
  std::vector<Triangle> t;
  for (int axis = 0; axis < 3; ++axis)
    for (double side : {-a, a}) {
      auto at = [&](double u, double v) {
        Vec3 p;
        double* c[3] = {&p.x, &p.y, &p.z};
        *c[axis] = side;
        *c[(axis + 1) % 3] = u;
        *c[(axis + 2) % 3] = v;
        return p;
      };
      t.push_back({at(-a, -a), at(a, -a), at(a, a)});
      t.push_back({at(-a, -a), at(a, a), at(-a, a)});
    }
  return t;
}
// Signed distance of a point to that cube (negative inside), the oracle.
double boxDistance(const Vec3& p, double a) {
  const Vec3 q{std::abs(p.x) - a, std::abs(p.y) - a, std::abs(p.z) - a};
  const Vec3 out{std::max(q.x, 0.0), std::max(q.y, 0.0), std::max(q.z, 0.0)};
  return norm(out) + std::min(std::max({q.x, q.y, q.z}), 0.0);
}
}  // namespace

TEST_CASE("walls block capsules that would overlap them: plane, cylinder, closed and open meshes", "[dem][geometry]") {
  const PlaneWall floor("floor", 0, {0, 0, 0}, {0, 0, 1});
  CHECK_FALSE(floor.blocks({0, 0, 1e-3}, {1, 0, 0}, 5e-3, 1e-3));  // resting on it
  CHECK(floor.blocks({0, 0, 2e-3}, Vec3{1, 0, -1} * std::sqrt(0.5), 5e-3, 1e-3));
  const CylinderWall drum("drum", 0, {0, 0, 0}, {0, 0, 1}, 0.05, true), shaft("shaft", 0, {0, 0, 0}, {0, 0, 1}, 0.005, false);
  CHECK_FALSE(drum.blocks({0.03, 0, 0.1}, {1, 0, 0}, 0.01, 0.01));  // its end touches the drum
  CHECK(drum.blocks({0.031, 0, 0.1}, {1, 0, 0}, 0.01, 0.01));
  CHECK_FALSE(shaft.blocks({0.02, 0, 0.1}, {0, 1, 0}, 0.03, 1e-3));  // passes 2 cm from the axis
  CHECK_FALSE(shaft.blocks({0.02, 0, 0.1}, {1, 0, 0}, 0.01, 1e-3));   // radial, tip 9 mm from the axis
  CHECK(shaft.blocks({0.015, 0, 0.1}, {1, 0, 0}, 0.01, 1e-3));        // tip 4 mm from the axis

  const double a = 0.01;
  const MeshWall box("box", 0, cube(a), {0, 0, 0}, {0, 0, 1});
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g;
  int blocked = 0, clear = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const Vec3 c{0.012 * g(rng), 0.012 * g(rng), 0.012 * g(rng)};
    Vec3 ax{g(rng), g(rng), g(rng)};
    ax = (1.0 / norm(ax)) * ax;
    const double h = 4e-3 * std::abs(g(rng)), R = 1e-3;
    double d = INFINITY;
    for (int k = 0; k <= 2000; ++k) d = std::min(d, boxDistance(c + (h * (2.0 * k / 2000 - 1)) * ax, a));
    if (std::abs(d - R) < 2e-5) continue;  // within the oracle's sampling error
    const bool expect = d < R;
    CHECK(box.blocks(c, ax, h, R) == expect);
    (expect ? blocked : clear) += 1;
  }
  CHECK(blocked > 300);
  CHECK(clear > 300);
  // A single face bounds nothing: only nearness to it blocks.
  const MeshWall sheet("sheet", 0, {cube(a)[0], cube(a)[1]}, {0, 0, 0}, {0, 0, 1});
  CHECK_FALSE(sheet.blocks({0.02, 0, 0}, {0, 1, 0}, 1e-3, 1e-3));
  CHECK(sheet.blocks({-a + 5e-4, 0, 0}, {0, 1, 0}, 1e-3, 1e-3));
}

TEST_CASE("a step's rotation is Eigen's angle-axis rotation, on both sides of the small-angle series", "[dem][geometry]") {
  // rotateBy uses Taylor series of cos and sin below |θ| = 0.02 rad and libm above; Eigen's
  // AngleAxis is the independent reference. Angles from 1e-9 rad (a resting rod) to 1 rad.
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  double worst = 0;
  for (double angle : {1e-9, 1e-6, 1e-4, 1e-3, 0.005, 0.0199, 0.0201, 0.05, 0.3, 1.0})
    for (int k = 0; k < 200; ++k) {
      Vec3 u{g(rng), g(rng), g(rng)};
      u = (1.0 / norm(u)) * u;
      const Quat q = normalized(Quat{g(rng), g(rng), g(rng), g(rng)});
      const Quat r = rotateBy(q, angle * u);
      const Eigen::Quaterniond e = Eigen::Quaterniond(Eigen::AngleAxisd(angle, Eigen::Vector3d(u.x, u.y, u.z))) *
                                   Eigen::Quaterniond(q.w, q.x, q.y, q.z);
      worst = std::max({worst, std::abs(r.w - e.w()), std::abs(r.x - e.x()), std::abs(r.y - e.y()), std::abs(r.z - e.z())});
    }
  INFO("largest difference in a component " << worst);
  CHECK(worst < 4e-16);
  CHECK(rotateBy(Quat{0.5, 0.5, 0.5, 0.5}, {0, 0, 0}).w == 0.5);  // no turn: unchanged
}

TEST_CASE("the vectorised Verlet halves give the bits of one particle at a time, turning slowly and fast", "[dem][geometry]") {
  // firstHalfStep and secondHalfStep inline updateOmega, rotateBy and setOrientation with selects
  // for their branches, and leave the rods that turn by 0.02 rad or more to Particles::turn. The
  // reference is those calls one particle at a time (the integration before the vectorised loop).
  // Spheres and rods of three aspect ratios, turning per step by nothing, 1e-6 rad, just below and
  // above the series' 0.02 rad and by 0.3 rad, over several 64-particle chunks and a range that
  // starts and ends inside one; the last 100 are spheres, so that some chunks hold no rod (the
  // loop that does not turn).
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  const double dt = 2e-5;
  Particles p;
  const double angles[] = {0.0, 1e-6, 0.0195, 0.0205, 0.3};
  for (int n = 0; n < 400; ++n) {
    const double R = 1e-3, L = (n % 4 == 0 || n >= 300) ? 2 * R : R * (4 + 6 * (n % 3));
    const std::size_t i = p.add(n + 1, 0, R, L, 1500.0, {g(rng), g(rng), g(rng)}, normalized(Quat{g(rng), g(rng), g(rng), g(rng)}));
    p.setVelocity(i, {g(rng), g(rng), g(rng)});
    Vec3 u{g(rng), g(rng), g(rng)};
    const double angle = angles[n % 5];
    p.setOmega(i, (angle / dt / norm(u)) * u);
    // Forces; torques small enough not to move a turn across 0.02 rad, none where a rod rests.
    p.fx[i] = 1e-3 * g(rng), p.fy[i] = 1e-3 * g(rng), p.fz[i] = 1e-3 * g(rng);
    const double tq = angle == 0 ? 0.0 : 1e-12;
    p.tx[i] = tq * g(rng), p.ty[i] = tq * g(rng), p.tz[i] = tq * g(rng);
  }
  const auto reference = [dt](Particles& q, std::size_t first, std::size_t last, bool first_half) {
    const double h = 0.5 * dt;
    for (std::size_t i = first; i < last; ++i) {
      const double im = 1.0 / q.mass[i];
      q.vx[i] += h * im * q.fx[i], q.vy[i] += h * im * q.fy[i], q.vz[i] += h * im * q.fz[i];
      q.Lx[i] += h * q.tx[i], q.Ly[i] += h * q.ty[i], q.Lz[i] += h * q.tz[i];
      if (first_half) q.x[i] += dt * q.vx[i], q.y[i] += dt * q.vy[i], q.z[i] += dt * q.vz[i];
      q.updateOmega(i);
      if (first_half && q.half[i] > 0) {
        q.setOrientation(i, rotateBy(q.orientation(i), dt * q.omega(i)));
        q.updateOmega(i);
      }
    }
  };
  const auto sameBits = [](const ParticleColumn<double>& a, const ParticleColumn<double>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
  };
  for (const auto& [first, last] : {std::pair<std::size_t, std::size_t>{0, 400}, {37, 171}, {290, 400}}) {
    Particles a = p, b = p;
    firstHalfStep(a, first, last, dt);
    reference(b, first, last, true);
    for (int step = 0; step < 3; ++step) {  // and again from the turned state
      secondHalfStep(a, first, last, dt);
      reference(b, first, last, false);
      firstHalfStep(a, first, last, dt);
      reference(b, first, last, true);
    }
    using Column = ParticleColumn<double> Particles::*;
    const std::pair<const char*, Column> written[] = {
        {"x", &Particles::x},   {"y", &Particles::y},   {"z", &Particles::z},   {"vx", &Particles::vx}, {"vy", &Particles::vy},
        {"vz", &Particles::vz}, {"Lx", &Particles::Lx}, {"Ly", &Particles::Ly}, {"Lz", &Particles::Lz}, {"qw", &Particles::qw},
        {"qx", &Particles::qx}, {"qy", &Particles::qy}, {"qz", &Particles::qz}, {"ax", &Particles::ax}, {"ay", &Particles::ay},
        {"az", &Particles::az}, {"wx", &Particles::wx}, {"wy", &Particles::wy}, {"wz", &Particles::wz}};
    for (const auto& [name, column] : written) {
      INFO("range " << first << " to " << last << ", column " << name);
      CHECK(sameBits(a.*column, b.*column));
    }
    // The particles outside the range are untouched, and the turns were as meant.
    if (first > 0) CHECK(a.qw[first - 1] == p.qw[first - 1]);
    // Rod 9 turns by about 0.3 rad a step (libm's path): four steps leave it far from where it began.
    REQUIRE(p.half[9] > 0);
    const Quat q0 = p.orientation(9), q1 = a.orientation(9);
    if (first == 0) CHECK(2 * std::acos(std::min(1.0, std::abs(q0.w * q1.w + q0.x * q1.x + q0.y * q1.y + q0.z * q1.z))) > 0.6);
  }
}
