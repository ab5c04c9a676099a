// A wall's reaction summed over blocks of particles in a fixed order, so that it does not depend
// on the number of threads: each block (kReductionBlock particles, whatever the thread count)
// sums into its own partial, and the partials and contact records (WallContact) are joined in
// block order.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "dem/math/Vec3.hpp"

namespace needle::dem {

// A contact a wall reports for breakage (internal loads): where on which particle, how hard.
struct WallContact {
  std::uint32_t particle;
  Vec3 point, force;  // lab frame; force on the particle
};

inline constexpr std::size_t kReductionBlock = 1024;
using WallPartial = std::array<double, 7>;  // force on the wall, torque about its reference, contacts

// The wall feels −F at the contact point.
inline void addReaction(WallPartial& q, const Vec3& F, const Vec3& point, const Vec3& reference) {
  const Vec3 t = cross(point - reference, -F);
  q[0] -= F.x;
  q[1] -= F.y;
  q[2] -= F.z;
  q[3] += t.x;
  q[4] += t.y;
  q[5] += t.z;
  q[6] += 1;
}

// One force computation's partials and contact records, block by block, kept between steps so
// that their storage is reused.
struct BlockSums {
  std::vector<WallPartial> parts;
  std::vector<std::vector<WallContact>> recs;  // empty unless contacts are recorded

  void begin(std::size_t blocks, bool record) {
    parts.assign(blocks, WallPartial{});
    recs.resize(record ? blocks : 0);
    for (auto& r : recs) r.clear();
  }
  std::vector<WallContact>* record(std::size_t b) { return recs.empty() ? nullptr : &recs[b]; }
  // The wall's resultant from the blocks' partials, and the blocks' contact records in order;
  // returns the number of contacts.
  std::size_t finish(std::vector<WallContact>* record, Vec3& force, Vec3& torque) const {
    WallPartial s{};
    for (const auto& q : parts)
      for (int d = 0; d < 7; ++d) s[d] += q[d];
    force = {s[0], s[1], s[2]};
    torque = {s[3], s[4], s[5]};
    if (record)
      for (const auto& r : recs) record->insert(record->end(), r.begin(), r.end());
    return static_cast<std::size_t>(s[6]);
  }
};

}  // namespace needle::dem
