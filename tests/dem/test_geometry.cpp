// Geometry: closest points of segments in every configuration, capsule mass and inertia in
// their limits, closest points on triangles, STL in both formats.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>

#include "common/errors/InputError.hpp"
#include "dem/geometry/SegmentDistance.hpp"
#include "dem/geometry/TriangleDistance.hpp"
#include "dem/particles/Particles.hpp"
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
