// See Stl.hpp.
#include "dem/walls/Stl.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>

#include "common/errors/InputError.hpp"

namespace needle::dem {

std::vector<Triangle> readStl(const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) throw InputError(file.string() + ": STL file not found");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot be read");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string data = ss.str();
  std::vector<Triangle> tris;
  auto finite = [&](const Triangle& t, std::size_t k) {
    for (const Vec3& v : t)
      if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
        throw InputError(file.string() + ": triangle " + std::to_string(k) + " has a non-finite vertex");
  };
  if (data.size() >= 84) {
    std::uint32_t n = 0;
    std::memcpy(&n, data.data() + 80, 4);
    if (data.size() == 84 + 50ull * n) {  // binary
      for (std::uint32_t k = 0; k < n; ++k) {
        const char* r = data.data() + 84 + 50ull * k + 12;
        Triangle t;
        for (int v = 0; v < 3; ++v) {
          float f[3];
          std::memcpy(f, r + 12 * v, 12);
          t[v] = {f[0], f[1], f[2]};
        }
        finite(t, k);
        tris.push_back(t);
      }
      if (tris.empty()) throw InputError(file.string() + ": the binary STL holds no triangles");
      return tris;
    }
  }
  std::istringstream text(data);
  std::string word;
  if (!(text >> word) || word != "solid")
    throw InputError(file.string() + ": neither binary STL (size 84 + 50 n bytes) nor ASCII STL (starts with 'solid')");
  std::size_t line_tri = 0;
  while (text >> word) {
    if (word != "vertex") continue;
    Triangle t;
    for (int v = 0; v < 3; ++v) {
      if (v > 0 && (!(text >> word) || word != "vertex"))
        throw InputError(file.string() + ": facet " + std::to_string(line_tri) + ": expected 3 vertices");
      if (!(text >> t[v].x >> t[v].y >> t[v].z))
        throw InputError(file.string() + ": facet " + std::to_string(line_tri) + ": a vertex needs three numbers");
    }
    finite(t, line_tri++);
    tris.push_back(t);
  }
  if (tris.empty()) throw InputError(file.string() + ": the ASCII STL holds no facets");
  return tris;
}

void writeStlAscii(const std::filesystem::path& file, const std::vector<Triangle>& tris) {
  std::ofstream out(file);
  out.precision(17);
  out << "solid needlebreak\n";
  for (const Triangle& t : tris) {
    Vec3 n = cross(t[1] - t[0], t[2] - t[0]);
    const double l = norm(n);
    if (l > 0) n = (1.0 / l) * n;
    out << " facet normal " << n.x << ' ' << n.y << ' ' << n.z << "\n  outer loop\n";
    for (const Vec3& v : t) out << "   vertex " << v.x << ' ' << v.y << ' ' << v.z << '\n';
    out << "  endloop\n endfacet\n";
  }
  out << "endsolid needlebreak\n";
}

}  // namespace needle::dem
