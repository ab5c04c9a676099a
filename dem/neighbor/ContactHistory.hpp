// What the contacts of a neighbour list's pairs remember from step to step: per pair and slot a
// tangential spring, which slots touch, the overlap a contact was born with (breakage), and,
// while breakage records them, each contact's point and force. Indexed by the list's pair order.
#pragma once
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "dem/checkpoint/Archive.hpp"

namespace needle::dem {

// The pairs of a list before a rebuild, for ContactHistory::carryOver: their indices and the ids
// of the particles at the time they were formed.
struct PairsBefore {
  std::vector<std::uint32_t> first, second;
  std::vector<long long> ids;
};

class ContactHistory {
 public:
  // slots: 1 (spheres) or 3 (rods: the closest-point contact and the two end contacts of nearly
  // parallel rods). offsets: keep each slot's birth overlap (breakage only: without it all zero).
  ContactHistory(int slots, bool offsets) : slots_(slots), offsets_(offsets) {}
  int slots() const { return slots_; }
  bool hasOffsets() const { return offsets_; }
  std::size_t pairs() const { return touching.size(); }

  // Per slot of pair k the tangential spring (3 doubles). Slot 0 (the closest-point contact) of
  // pair k is xi[3k ..]. Slots 1 and 2 exist only for the pairs that can come within 6° of
  // parallel before the next build (NeighborList::build): end_slots[k] = e, and they are
  // xi[3P + 6e ..] and xi[3P + 6e + 3 ..]. Most rod pairs cross at larger angles, so they hold
  // one spring, not three.
  std::vector<double> xi;
  std::vector<std::uint32_t> end_slots;  // pairs (rod lists only): kNoEnds, or the pair's place among the end springs
  static constexpr std::uint32_t kNoEnds = 0xffffffffu;
  std::vector<std::uint8_t> touching;  // pairs: bit s set while slot s touches
  std::vector<double> offset;          // pairs × slots: overlap a contact was born with (hasOffsets)
  // While recording (breakage), per slot a pair holds a spring for: the contact point and the
  // force on the first particle (6 doubles), laid out as the springs at twice their index, so
  // most pairs hold one record, not three. Valid where `touching` has the slot's bit.
  std::vector<double> records;

  // The spring of pair k's slot (nullptr: a slot the pair does not hold).
  const double* spring(std::size_t k, int slot) const { return springIn(xi, end_slots, k, slot); }
  double* spring(std::size_t k, int slot) { return springIn(xi, end_slots, k, slot); }
  // Whether the last force computation recorded the contacts, and pair k's record of a slot it
  // holds: its point and the force on the first particle.
  bool recorded() const { return records.size() == recordsSize(); }
  const double* record(std::size_t k, int slot) const { return &records[2 * static_cast<std::size_t>(spring(k, slot) - xi.data())]; }
  // For the kernel that writes them: the size the records take, and the record of the slot
  // whose spring starts at xi[spring].
  std::size_t recordsSize() const { return 2 * xi.size(); }
  double* recordOf(std::size_t spring) { return &records[2 * spring]; }

  // Whether a slot may hold a birth overlap, per block of kOffsetBlock consecutive pairs (the
  // rod kernel's batch): false only while every offset of the block is zero. Set by a rebuild or
  // load from the offsets, by breakage where it gives one (markOffsetHeld), and by the force
  // kernel that relaxes them, block by block. The kernel skips the overlaps of the blocks that
  // hold none: an overlap of zero changes nothing, so the results are the same.
  static constexpr std::size_t kOffsetBlock = 64;
  bool offsetsHeld() const;  // in any block
  bool offsetsHeldIn(std::size_t block) const { return offset_blocks_[block] != 0; }
  void setBlockOffsetsHeld(std::size_t block, bool held) { offset_blocks_[block] = offsets_ && held; }
  void markOffsetHeld(std::size_t pair) { setBlockOffsetsHeld(pair / kOffsetBlock, true); }
  // Every block at once (a test visits all overlaps at every step with it).
  void setOffsetsHeld(bool held);

  // A pair key made of the two particle ids (smaller first).
  static std::uint64_t key(long long a, long long b);
  // History to give to the pair (a, b) at the next rebuild (breakage hands a parent's contact
  // histories to the daughter that holds each contact point): springs (slots × 3 values, in
  // slot order), overlap offsets (slots; nullptr without offsets) and which slots touch, as
  // they were with a the pair's first particle. opposed: whether the two axes point opposite
  // ways (dot < 0). If the new list makes b the first, carryOver turns the history round
  // (turnedRound).
  void handOver(long long a, long long b, const double* xi, const double* offsets, std::uint8_t touching, bool opposed);
  // After a rebuild: the histories of the new pairs (first, second, between particles of `ids`)
  // with the spring layout `end_slots`, each from the hand-over or else from the same pair of
  // `before`; every other pair starts untouched.
  void carryOver(const PairsBefore& before, const std::vector<std::uint32_t>& first, const std::vector<std::uint32_t>& second,
                 const std::vector<long long>& ids, std::vector<std::uint32_t> end_slots);

  // The pairs renumbered with their particles (NeighborList::renumber): new pair k is old pair
  // from[k]; turned[k] says whether it is now taken the other way round (kTurned, with the axes
  // opposed: kTurnedOpposed), as turnedRound turns a handed history. The end springs keep their
  // places (end_slots moves with its pair); the records are dropped (the next forces make them).
  static constexpr std::uint8_t kSameWay = 0, kTurned = 1, kTurnedOpposed = 2;
  void reorder(const std::vector<std::uint32_t>& from, const std::vector<std::uint8_t>& turned);

  // The histories, so that a restarted run continues bit for bit (pairs: the list's).
  void save(ArchiveWriter& a) const;
  void load(ArchiveReader& a, std::size_t pairs);
  std::size_t bytes() const;

 private:
  // The layout of the springs (see xi), for these arrays or the ones a rebuild replaces.
  template <class Springs>
  static auto springIn(Springs& xi, const std::vector<std::uint32_t>& end_slots, std::size_t k, int slot) -> decltype(&xi[0]) {
    if (slot == 0) return &xi[3 * k];
    const std::uint32_t e = end_slots.empty() ? kNoEnds : end_slots[k];
    if (e == kNoEnds) return nullptr;
    return &xi[3 * end_slots.size() + 6 * static_cast<std::size_t>(e) + 3 * (slot - 1)];
  }
  void findOffsetsHeld();  // offset_blocks_ from offset
  int slots_;
  bool offsets_;
  std::vector<std::uint8_t> offset_blocks_;  // per block of kOffsetBlock pairs: whether it may hold an overlap
  struct Handed {
    long long first = 0;  // the id the history was the first particle's
    std::vector<double> xi, offset;
    std::uint8_t touching = 0;
    bool opposed = false;
  };
  // A handed history for the pair taken the other way round. A spring is the first particle's
  // tangential displacement relative to the second: it changes sign. The end slots 1 and 2 lie
  // at the low and the high end of the overlap along the second rod's axis (capsuleSlots): of
  // nearly parallel rods, the same ends along the other rod's axis if the axes point the same
  // way, and swapped if they point opposite ways.
  static Handed turnedRound(const Handed& h, int slots);
  // The same in place, on one pair's springs (slot order; nullptr: a slot not held), overlap
  // offsets (slots values; nullptr: none) and touching bits.
  static void turnRound(double* const (&springs)[3], double* offsets, std::uint8_t& touches, bool opposed, int slots);
  std::unordered_map<std::uint64_t, Handed> handover_;
};

}  // namespace needle::dem
