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

void ContactHistory::turnRound(double* const (&springs)[3], double* offsets, std::uint8_t& touches, bool opposed, int slots) {
  for (int slot = 0; slot < slots; ++slot)
    if (double* x = springs[slot]) x[0] = -x[0], x[1] = -x[1], x[2] = -x[2];
  if (slots != 3 || !opposed) return;
  if (springs[1] && springs[2]) std::swap_ranges(springs[1], springs[1] + 3, springs[2]);
  if (offsets) std::swap(offsets[1], offsets[2]);
  const std::uint8_t t = touches;
  touches = static_cast<std::uint8_t>((t & 1) | ((t & 2) << 1) | ((t & 4) >> 1));
}

ContactHistory::Handed ContactHistory::turnedRound(const Handed& h, int slots) {
  Handed r = h;
  double* const springs[3] = {&r.xi[0], slots == 3 ? &r.xi[3] : nullptr, slots == 3 ? &r.xi[6] : nullptr};
  turnRound(springs, r.offset.size() == static_cast<std::size_t>(slots) ? r.offset.data() : nullptr, r.touching, h.opposed, slots);
  return r;
}

void ContactHistory::reorder(const std::vector<std::uint32_t>& from, const std::vector<std::uint8_t>& turned) {
  const std::size_t P = from.size();
  if (P != pairs() || turned.size() != P) throw std::logic_error("ContactHistory::reorder: the order does not list every pair");
  std::vector<double> xi0(3 * P);  // slot 0 of each pair; the end springs stay where they are
  std::vector<std::uint32_t> ends(end_slots.empty() ? 0 : P);
  std::vector<std::uint8_t> touches(P);
  std::vector<double> offsets(offset.size());
  for (std::size_t k = 0; k < P; ++k) {
    const std::size_t o = from[k];
    std::copy_n(&xi[3 * o], 3, &xi0[3 * k]);
    if (!ends.empty()) ends[k] = end_slots[o];
    touches[k] = touching[o];
    if (offsets_) std::copy_n(&offset[o * slots_], slots_, &offsets[k * slots_]);
  }
  std::copy(xi0.begin(), xi0.end(), xi.begin());
  end_slots = std::move(ends);
  touching = std::move(touches);
  offset = std::move(offsets);
  for (std::size_t k = 0; k < P; ++k) {
    if (turned[k] == kSameWay) continue;
    double* const springs[3] = {spring(k, 0), slots_ == 3 ? spring(k, 1) : nullptr, slots_ == 3 ? spring(k, 2) : nullptr};
    turnRound(springs, offsets_ ? &offset[k * slots_] : nullptr, touching[k], turned[k] == kTurnedOpposed, slots_);
  }
  records = {};
  findOffsetsHeld();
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
