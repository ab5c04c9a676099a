// See SpatialOrder.hpp.
#include "dem/neighbor/SpatialOrder.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

namespace needle::dem {

std::vector<std::uint32_t> spatialOrder(const Particles& p, double bin) {
  if (!(bin > 0)) throw std::logic_error("spatialOrder: the bin width must be positive");
  const std::size_t n = p.size();
  const std::array<const ParticleColumn<double>*, 3> centre{&p.x, &p.y, &p.z};
  std::array<double, 3> lo{}, extent{};
  for (int d = 0; d < 3; ++d) {
    const auto [mn, mx] = std::minmax_element(centre[d]->begin(), centre[d]->end());
    lo[d] = n ? *mn : 0.0;
    extent[d] = n ? *mx - *mn : 0.0;
  }
  // Axes from the slowest (the longest extent) to the fastest.
  std::array<int, 3> axis{0, 1, 2};
  std::stable_sort(axis.begin(), axis.end(), [&](int a, int b) { return extent[a] > extent[b]; });
  // At most 2^20 bins an axis (a particle flung far away widens them), so the key fits 64 bits.
  const double width = std::max({bin, extent[0] / 1048576, extent[1] / 1048576, extent[2] / 1048576});
  std::array<std::uint64_t, 3> bins{};
  for (int d = 0; d < 3; ++d) bins[d] = static_cast<std::uint64_t>(extent[d] / width) + 1;
  std::vector<std::uint64_t> key(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint64_t k = 0;
    for (int a : axis) {
      const double c = ((*centre[a])[i] - lo[a]) / width;
      if (!std::isfinite(c)) throw std::runtime_error("spatialOrder: particle id " + std::to_string(p.id[i]) + " has a non-finite centre");
      k = k * bins[a] + std::min(static_cast<std::uint64_t>(c), bins[a] - 1);
    }
    key[i] = k;
  }
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return key[a] < key[b]; });
  return order;
}

}  // namespace needle::dem
