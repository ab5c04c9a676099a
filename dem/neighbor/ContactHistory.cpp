// See ContactHistory.hpp.
#include "dem/neighbor/ContactHistory.hpp"

#include <algorithm>
#include <stdexcept>

#include "dem/math/Capacity.hpp"

namespace needle::dem {

std::uint64_t ContactHistory::key(long long a, long long b) {
  const auto lo = static_cast<std::uint64_t>(std::min(a, b)), hi = static_cast<std::uint64_t>(std::max(a, b));
  return (hi << 32) ^ lo;  // ids fit in 32 bits for any scene this code runs
}

void ContactHistory::handOver(long long a, long long b, const double* springs, const double* offsets, std::uint8_t touches,
                              bool opposed) {
  Handed& h = handover_[key(a, b)];
  h.first = a;
  h.xi.assign(springs, springs + 3 * slots_);
  if (offsets) h.offset.assign(offsets, offsets + slots_);
  h.touching = touches;
  h.opposed = opposed;
}

ContactHistory::Handed ContactHistory::turnedRound(const Handed& h, int slots) {
  Handed r = h;
  for (double& x : r.xi) x = -x;
  if (slots == 3 && h.opposed) {
    std::swap_ranges(r.xi.begin() + 3, r.xi.begin() + 6, r.xi.begin() + 6);
    if (r.offset.size() == 3) std::swap(r.offset[1], r.offset[2]);
    const std::uint8_t t = h.touching;
    r.touching = static_cast<std::uint8_t>((t & 1) | ((t & 2) << 1) | ((t & 4) >> 1));
  }
  return r;
}

void ContactHistory::carryOver(const PairsBefore& before, const std::vector<std::uint32_t>& first,
                               const std::vector<std::uint32_t>& second, const std::vector<long long>& ids,
                               std::vector<std::uint32_t> new_end_slots) {
  const std::vector<double> old_xi = std::move(xi), old_offset = std::move(offset);
  const std::vector<std::uint32_t> old_end_slots = std::move(end_slots);
  const std::vector<std::uint8_t> old_touching = std::move(touching);
  const std::size_t P = first.size();
  end_slots = std::move(new_end_slots);
  std::size_t ends = 0;
  for (std::uint32_t e : end_slots) ends += e != kNoEnds;
  xi.assign(3 * P + 6 * ends, 0.0);
  if (offsets_) offset.assign(P * slots_, 0.0);
  touching.assign(P, 0);
  // Puts the springs from(slot) (nullptr: none) into the slots pair k holds.
  auto take = [&](std::size_t k, auto&& from) {
    for (int slot = 0; slot < slots_; ++slot) {
      double* to = spring(k, slot);
      const double* src = from(slot);
      if (to && src) std::copy_n(src, 3, to);
    }
  };
  // Both lists are sorted by (first, second) index, so one merge finds each pair's old entry.
  // Particles keep their index between builds (breakage gives the parent's index to one
  // daughter, with a new id, and appends the other), so a match also needs the same ids; a
  // daughter's pairs get their histories from the hand-over instead.
  std::size_t o = 0;
  const std::size_t O = before.first.size();
  for (std::size_t k = 0; k < P; ++k) {
    const auto ho = handover_.empty() ? handover_.end() : handover_.find(key(ids[first[k]], ids[second[k]]));
    if (ho != handover_.end()) {
      const Handed h = ho->second.first == ids[first[k]] ? ho->second : turnedRound(ho->second, slots_);
      take(k, [&](int slot) { return &h.xi[3 * slot]; });
      if (offsets_) std::copy(h.offset.begin(), h.offset.end(), &offset[k * slots_]);
      touching[k] = h.touching;
      continue;
    }
    while (o < O && (before.first[o] < first[k] || (before.first[o] == first[k] && before.second[o] < second[k]))) ++o;
    if (o == O || before.first[o] != first[k] || before.second[o] != second[k]) continue;
    if (before.ids[first[k]] != ids[first[k]] || before.ids[second[k]] != ids[second[k]]) continue;
    take(k, [&](int slot) { return springIn(old_xi, old_end_slots, o, slot); });
    if (offsets_) std::copy_n(&old_offset[o * slots_], slots_, &offset[k * slots_]);
    touching[k] = old_touching[o];
  }
  handover_.clear();
  findOffsetsHeld();
}

void ContactHistory::save(ArchiveWriter& a) const {
  a.put(xi);
  a.put(end_slots);
  a.put(touching);
  a.put(offset);
}

void ContactHistory::load(ArchiveReader& a, std::size_t pairs) {
  std::vector<double> springs, offsets;
  std::vector<std::uint32_t> ends;
  std::vector<std::uint8_t> touches;
  a.get(springs);
  a.get(ends);
  a.get(touches);
  a.get(offsets);
  if (touches.size() != pairs) throw std::runtime_error("checkpoint: the contact histories do not match the neighbour list's pairs");
  if (offsets_ && offsets.size() != pairs * slots_)
    throw std::runtime_error("checkpoint: the neighbour list has no overlap offsets, which this scene's breakage needs");
  xi = std::move(springs);
  end_slots = std::move(ends);
  touching = std::move(touches);
  offset = offsets_ ? std::move(offsets) : std::vector<double>{};
  records = {};
  findOffsetsHeld();
}

void ContactHistory::findOffsetsHeld() {
  setOffsetsHeld(false);
  for (std::size_t k = 0; k < offset.size(); ++k)
    if (offset[k] != 0) markOffsetHeld(k / slots_);
}

bool ContactHistory::offsetsHeld() const {
  return std::find(offset_blocks_.begin(), offset_blocks_.end(), std::uint8_t{1}) != offset_blocks_.end();
}

void ContactHistory::setOffsetsHeld(bool held) {
  offset_blocks_.assign(offsets_ ? (pairs() + kOffsetBlock - 1) / kOffsetBlock : 0, held);
}

std::size_t ContactHistory::bytes() const { return capacityBytes(xi, end_slots, touching, offset, offset_blocks_, records); }

}  // namespace needle::dem
