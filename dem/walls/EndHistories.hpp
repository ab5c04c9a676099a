// The contact history an analytic wall keeps per particle: a tangential spring and a birth
// overlap at each end of the core segment (end 0 = centre + h·axis, end 1 = centre − h·axis).
#pragma once
#include <algorithm>
#include <cstdint>
#include <vector>

#include "dem/math/Capacity.hpp"

namespace needle::dem {

struct EndHistories {
  std::vector<double> xi;              // particles × 2 ends × 3
  std::vector<double> offset;          // particles × 2 ends: overlap a new end was born with
  std::vector<std::uint8_t> touching;  // particles: had a contact last step (history to clear)

  void resize(std::size_t particles) {
    xi.resize(6 * particles, 0.0);
    offset.resize(2 * particles, 0.0);
    touching.resize(particles, 0);
  }
  void clear(std::size_t i) {
    offset[2 * i] = offset[2 * i + 1] = 0;
    std::fill_n(&xi[6 * i], 6, 0.0);
    touching[i] = 0;
  }
  // After a split: the daughter at `parent` keeps end 1, the new one at `daughter` takes end 0;
  // each one's other end is its new cap, which starts force-free at the overlap it was born
  // with (parent_cap, daughter_cap: the wall's overlap of those ends, negative if apart).
  void split(std::size_t parent, std::size_t daughter, double parent_cap, double daughter_cap) {
    std::copy_n(&xi[6 * parent], 3, &xi[6 * daughter]);
    offset[2 * daughter] = offset[2 * parent];
    std::fill_n(&xi[6 * daughter + 3], 3, 0.0);
    std::fill_n(&xi[6 * parent], 3, 0.0);
    offset[2 * parent] = std::max(0.0, parent_cap);
    offset[2 * daughter + 1] = std::max(0.0, daughter_cap);
    touching[daughter] = touching[parent] = 1;
  }
  std::size_t bytes() const { return capacityBytes(xi, offset, touching); }
  void save(std::vector<double>& out) const {
    out.push_back(static_cast<double>(xi.size()));
    out.insert(out.end(), xi.begin(), xi.end());
    out.insert(out.end(), offset.begin(), offset.end());
  }
  void load(const double*& in) {
    const auto n = static_cast<std::size_t>(*in++);
    xi.assign(in, in + n);
    in += n;
    offset.assign(in, in + n / 3);
    in += n / 3;
    touching.assign(xi.size() / 6, 1);  // clears stale histories on the first step
  }
};

}  // namespace needle::dem
