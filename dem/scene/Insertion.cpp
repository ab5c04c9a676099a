// See Insertion.hpp.
#include "dem/scene/Insertion.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <unordered_map>

#include "common/errors/InputError.hpp"
#include "dem/geometry/SegmentDistance.hpp"

namespace needle::dem {

namespace {

// Uniform-grid overlap check against the particles placed so far.
class Placement {
 public:
  Placement(const Particles& p, double cell) : p_(p), cell_(cell) {
    for (std::size_t i = 0; i < p.size(); ++i) insert(i);
  }
  bool overlaps(const Vec3& c, const Vec3& a, double R, double h) const {
    const long cx = idx(c.x), cy = idx(c.y), cz = idx(c.z);
    for (long dz = -1; dz <= 1; ++dz)
      for (long dy = -1; dy <= 1; ++dy)
        for (long dx = -1; dx <= 1; ++dx) {
          const auto it = grid_.find(key(cx + dx, cy + dy, cz + dz));
          if (it == grid_.end()) continue;
          for (std::size_t j : it->second) {
            const SegmentPair s = closestPoints(c, a, h, p_.position(j), p_.axis(j), p_.half[j]);
            const double reach = R + p_.radius[j];
            if (norm2(s.p1 - s.p2) < reach * reach) return true;
          }
        }
    return false;
  }
  void insert(std::size_t i) { grid_[key(idx(p_.x[i]), idx(p_.y[i]), idx(p_.z[i]))].push_back(i); }

 private:
  long idx(double v) const { return static_cast<long>(std::floor(v / cell_)); }
  static long long key(long x, long y, long z) {
    return (static_cast<long long>(x) * 73856093LL) ^ (static_cast<long long>(y) * 19349663LL) ^
           (static_cast<long long>(z) * 83492791LL);
  }
  const Particles& p_;
  double cell_;
  std::unordered_map<long long, std::vector<std::size_t>> grid_;
};

void readCsv(const ParticleGroup& g, const Material& m, Particles& p) {
  std::ifstream in(g.csv);
  if (!in) throw InputError(g.csv.string() + ": particle CSV file not found or unreadable");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> cols;
  {
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cols.push_back(c);
  }
  auto col = [&](const std::string& name) -> int {
    for (std::size_t k = 0; k < cols.size(); ++k)
      if (cols[k] == name) return static_cast<int>(k);
    return -1;
  };
  for (const char* need : {"id", "x", "y", "z", "radius"})
    if (col(need) < 0) throw InputError(g.csv.string() + ": line 1: missing column \"" + need + "\" (need id,x,y,z,radius; optional vx,vy,vz,length,ax,ay,az)");
  long line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    std::vector<double> v;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) {
      try {
        std::size_t used = 0;
        v.push_back(std::stod(c, &used));
        if (used != c.size() && c.find_first_not_of(" \r", used) != std::string::npos) throw std::invalid_argument(c);
      } catch (const std::exception&) {
        throw InputError(g.csv.string() + ": line " + std::to_string(line_no) + ": \"" + c + "\" is not a number");
      }
    }
    if (v.size() != cols.size())
      throw InputError(g.csv.string() + ": line " + std::to_string(line_no) + ": expected " + std::to_string(cols.size()) + " values");
    auto get = [&](const char* name, double fallback) { const int k = col(name); return k >= 0 ? v[k] : fallback; };
    const double R = get("radius", 0);
    const double L = get("length", 2 * R);
    if (!(R > 0) || L < 2 * R - 1e-15 * R)
      throw InputError(g.csv.string() + ": line " + std::to_string(line_no) + ": need radius > 0 and length >= 2 radius");
    Vec3 a{get("ax", 0), get("ay", 0), get("az", 1)};
    a = (1.0 / norm(a)) * a;
    const std::size_t i = p.add(static_cast<long long>(get("id", 0)), g.material_index, R, std::max(L, 2 * R), m.density,
                                {get("x", 0), get("y", 0), get("z", 0)}, fromAxis(a));
    p.setVelocity(i, {get("vx", 0), get("vy", 0), get("vz", 0)});
    p.setOmega(i, {get("wx", 0), get("wy", 0), get("wz", 0)});
  }
}

}  // namespace

void insertParticles(const Scene& scene, Particles& p, std::mt19937_64& rng, const std::vector<std::unique_ptr<Wall>>& walls) {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  long long next_id = 1;
  for (std::size_t gi = 0; gi < scene.groups.size(); ++gi) {
    const ParticleGroup& g = scene.groups[gi];
    const Material& m = scene.materials.materials[g.material_index];
    if (!g.csv.empty()) {
      readCsv(g, m, p);
      for (long long id : p.id) next_id = std::max(next_id, id + 1);
      continue;
    }
    double max_len = 0;
    std::vector<double> ars(g.count);
    for (long k = 0; k < g.count; ++k) {
      double ar = g.ar_value;
      if (g.ar_form == "gaussian") do ar = g.ar_mean + g.ar_sd * normal(rng); while (ar < g.ar_min);
      if (g.ar_form == "list") ar = g.ar_list[k];
      ars[k] = ar;
      max_len = std::max(max_len, 2 * g.radius * ar);
    }
    for (std::size_t i = 0; i < p.size(); ++i) max_len = std::max(max_len, p.length[i]);
    Placement placed(p, max_len);
    for (long k = 0; k < g.count; ++k) {
      const double R = g.radius, L = 2 * R * ars[k], h = 0.5 * (L - 2 * R);
      bool ok = false;
      for (int attempt = 0; attempt < 2000 && !ok; ++attempt) {
        Vec3 a = g.fixed_axis;
        if (g.orientation == "random") {
          a = {normal(rng), normal(rng), normal(rng)};
          a = (1.0 / norm(a)) * a;
        }
        const Vec3 ext{std::abs(a.x) * h + R, std::abs(a.y) * h + R, std::abs(a.z) * h + R};
        Vec3 c;
        if (g.region == "box") {
          const Vec3 lo = g.box_min + ext, hi = g.box_max - ext;
          if (lo.x > hi.x || lo.y > hi.y || lo.z > hi.z) continue;
          c = {lo.x + (hi.x - lo.x) * unit(rng), lo.y + (hi.y - lo.y) * unit(rng), lo.z + (hi.z - lo.z) * unit(rng)};
        } else {
          const double rmax = g.cyl_radius - std::hypot(ext.x, ext.y);  // keeps the ends inside the disk
          const double zlo = g.z_min + ext.z, zhi = g.z_max - ext.z;
          if (rmax <= 0 || zlo > zhi) continue;
          const double rr = rmax * std::sqrt(unit(rng)), phi = 2 * M_PI * unit(rng);
          c = {g.cyl_center.x + rr * std::cos(phi), g.cyl_center.y + rr * std::sin(phi), zlo + (zhi - zlo) * unit(rng)};
        }
        if (placed.overlaps(c, a, R, h)) continue;
        if (std::any_of(walls.begin(), walls.end(), [&](const auto& w) { return w->blocks(c, a, h, R); })) continue;
        const std::size_t i = p.add(next_id++, g.material_index, R, L, m.density, c, fromAxis(a));
        p.setVelocity(i, g.velocity);
        placed.insert(i);
        ok = true;
      }
      if (!ok)
        throw InputError(scene.path.string() + ": /particles/" + std::to_string(gi) + "/region: could place only " +
                         std::to_string(k) + " of " + std::to_string(g.count) +
                         " particles without overlap with each other or the walls (enlarge the region or insert fewer)");
    }
  }
}

}  // namespace needle::dem
