// See NeighborList.hpp.
#include "dem/neighbor/NeighborList.hpp"

#include "dem/math/Capacity.hpp"

#include <algorithm>
#include <numeric>
#include <atomic>
#include <cmath>
#include <stdexcept>

#include "dem/geometry/SegmentDistance.hpp"
#include "dem/neighbor/PairSearch.hpp"
#include "dem/parallel/Parallel.hpp"

namespace needle::dem {

bool NeighborList::withinSkin(const Particles& p, std::size_t i, std::size_t j) const {
  const double reach = p.radius[i] + p.radius[j] + skin_;
  const double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j], dz = p.z[i] - p.z[j];
  const double bound = reach + p.half[i] + p.half[j];
  if (dx * dx + dy * dy + dz * dz >= bound * bound) return false;
  if (p.half[i] == 0 && p.half[j] == 0) return true;
  const SegmentPair s = closestPoints(p.position(i), p.axis(i), p.half[i], p.position(j), p.axis(j), p.half[j]);
  return norm2(s.p1 - s.p2) < reach * reach;
}

std::vector<double> NeighborList::turnBounds(const Particles& p) const {
  // The ends of a rod each move at most skin/2 before a rebuild, so its unit axis moves by a
  // chord of at most skin/(2h): it turns by at most 2 asin(skin/(4h)). A sphere never turns
  // parallel (it has no end contacts): infinity.
  std::vector<double> t(p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    t[i] = p.half[i] == 0 ? INFINITY : 2 * std::asin(std::min(1.0, skin_ / (4 * p.half[i])));
  return t;
}

bool NeighborList::needsRebuild(const Particles& p) const {
  if (!builtFor(p)) return true;
  const std::size_t n = p.size();
  // On the threads of the particle loops (ThreadRanges), so that each reads the positions its own
  // core has just written (read on one thread, they were fetched into that core, and the other
  // thread's next write to them had to take them back).
  bool moved = false;
#pragma omp parallel reduction(|| : moved) if (runParallelLight(n))
  {
    const auto [first, last] = p.ranges.of(omp_get_thread_num(), omp_get_num_threads(), n);
    moved = movedHalfSkin(p, first, last);
  }
  return moved;
}

// In loops without branches that the compiler vectorises: a list of spheres compares the centres
// alone (their ends are the centre: the same test with half the memory read, which set its time at
// 32,000 spheres), any other both ends of every particle.
bool NeighborList::movedHalfSkin(const Particles& p, std::size_t first, std::size_t last) const {
  const double limit2 = 0.25 * skin_ * skin_;
  const double *x = p.x.data(), *y = p.y.data(), *z = p.z.data(), *r = ends_.data();
  unsigned moved = 0;
  if (endStride() == 3) {
#pragma omp simd reduction(| : moved)
    for (std::size_t i = first; i < last; ++i) {
      const double* e = r + 3 * i;
      const double d0 = x[i] - e[0], d1 = y[i] - e[1], d2 = z[i] - e[2];
      moved |= static_cast<unsigned>(d0 * d0 + d1 * d1 + d2 * d2 > limit2);
    }
    return moved != 0;
  }
  const double *ax = p.ax.data(), *ay = p.ay.data(), *az = p.az.data(), *half = p.half.data();
#pragma omp simd reduction(| : moved)
  for (std::size_t i = first; i < last; ++i) {
    const double h = half[i];
    const double* e = r + 6 * i;
    const double d0 = x[i] + h * ax[i] - e[0], d1 = y[i] + h * ay[i] - e[1], d2 = z[i] + h * az[i] - e[2];
    const double d3 = x[i] - h * ax[i] - e[3], d4 = y[i] - h * ay[i] - e[4], d5 = z[i] - h * az[i] - e[5];
    moved |= static_cast<unsigned>(d0 * d0 + d1 * d1 + d2 * d2 > limit2) | static_cast<unsigned>(d3 * d3 + d4 * d4 + d5 * d5 > limit2);
  }
  return moved != 0;
}

// Bins finer than the longest rod: a particle searches the bins its reach (its own R + h, the
// largest R + h and the skin) meets, row by row, each row's bins one contiguous run of members.
// Bins as wide as the longest rod held about 400 rods each on the full-size needle bed (two bins
// in height), and all but 1 in 400 of the candidates they gave lay beyond reach.
void NeighborList::build(const Particles& p, long step) {
  ++builds_;
  built_at_ = step;
  PairsBefore before{std::move(first_), std::move(second_), std::move(ids_)};  // to carry the histories over
  PairsWithinSkin found = pairsWithinSkin(p, skin_);
  first_ = std::move(found.first);
  second_ = std::move(found.second);
  apart_ = found.apart;
  derive(p);
  history_.carryOver(before, first_, second_, ids_, endSlots(p));
  recordEnds(p);
}

// End springs for the rod pairs that can come within 6° of parallel (where end contacts begin,
// parallelBlend) before the next build: axes closer than 6° plus what both can turn
// (turnBounds), and 0.5° more for rounding. Most pairs are cleared by one comparison against
// the largest turn. Spheres hold none.
std::vector<std::uint32_t> NeighborList::endSlots(const Particles& p) const {
  if (slots_ != 3) return {};
  const std::size_t n = p.size(), P = first_.size();
  constexpr double kDeg = 3.14159265358979323846 / 180, kStart = 6.5 * kDeg;
  const std::vector<double> turn = turnBounds(p);
  double most = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (std::isfinite(turn[i])) most = std::max(most, turn[i]);
  const double cos_any = kStart + 2 * most < 90 * kDeg ? std::cos(kStart + 2 * most) : 0.0;
  std::vector<std::uint32_t> end_slots(P, ContactHistory::kNoEnds);
  std::uint32_t ends = 0;
  for (std::size_t k = 0; k < P; ++k) {
    const std::uint32_t i = first_[k], j = second_[k];
    const double c = std::abs(p.ax[i] * p.ax[j] + p.ay[i] * p.ay[j] + p.az[i] * p.az[j]);  // cos of the angle between axes
    if (!(c > cos_any) || !std::isfinite(turn[i]) || !std::isfinite(turn[j])) continue;
    const double limit = kStart + turn[i] + turn[j];
    if (limit >= 90 * kDeg || c > std::cos(limit)) end_slots[k] = ends++;
  }
  return end_slots;
}

void NeighborList::recordEnds(const Particles& p) {
  const std::size_t n = p.size();
  ends_.resize(endStride() * n);
  if (endStride() == 3) {  // spheres: the centre
    for (std::size_t i = 0; i < n; ++i) {
      if (p.half[i] != 0) throw std::logic_error("a neighbour list for spheres (one contact slot per pair) was given a rod");
      ends_[3 * i] = p.x[i], ends_[3 * i + 1] = p.y[i], ends_[3 * i + 2] = p.z[i];
    }
    return;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const double h = p.half[i];
    double* r = &ends_[6 * i];
    r[0] = p.x[i] + h * p.ax[i];
    r[1] = p.y[i] + h * p.ay[i];
    r[2] = p.z[i] + h * p.az[i];
    r[3] = p.x[i] - h * p.ax[i];
    r[4] = p.y[i] - h * p.ay[i];
    r[5] = p.z[i] - h * p.az[i];
  }
}

bool NeighborList::canSplit(const Particles& p, const std::vector<Split>& splits) const {
  return slots_ == 3 && ends_.size() == endStride() * (p.size() - splits.size());
}

void NeighborList::split(const Particles& p, const std::vector<Split>& splits) {
  const std::size_t before_n = ids_.size(), P = first_.size();
  if (!canSplit(p, splits)) throw std::logic_error("NeighborList::split: the list was not built for these particles before the split");
  std::vector<std::uint32_t> daughter_of(before_n, kNoSplit);
  for (const Split& s : splits) daughter_of[s.parent] = s.daughter;
  // The pairs a split adds, each with a daughter 2 as its second (the largest indices), sorted.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> added;
  for (std::size_t k = 0; k < P; ++k) {
    const std::uint32_t a = first_[k], b = second_[k], da = daughter_of[a], db = daughter_of[b];
    if (da != kNoSplit) added.emplace_back(b, da);
    if (db != kNoSplit) added.emplace_back(a, db);
    if (da != kNoSplit && db != kNoSplit) added.emplace_back(std::min(da, db), std::max(da, db));
  }
  for (const Split& s : splits) added.emplace_back(s.parent, s.daughter);
  std::sort(added.begin(), added.end());
  // Merged into the list, which stays ordered by (first, second). A pair with a daughter (a
  // split parent's index, or one appended) holds end springs; the others keep their layout.
  auto daughter = [&](std::uint32_t i) { return i >= before_n || daughter_of[i] != kNoSplit; };
  PairsBefore before{std::move(first_), std::move(second_), std::move(ids_)};
  const std::vector<std::uint32_t>& old_ends = history_.end_slots;
  first_ = {}, second_ = {};
  first_.reserve(P + added.size()), second_.reserve(P + added.size());
  std::vector<std::uint32_t> end_slots;
  end_slots.reserve(P + added.size());
  std::uint32_t ends = 0;
  auto push = [&](std::uint32_t a, std::uint32_t b, bool held) {
    first_.push_back(a), second_.push_back(b);
    end_slots.push_back(held || daughter(a) || daughter(b) ? ends++ : ContactHistory::kNoEnds);
  };
  std::size_t q = 0;
  for (std::size_t k = 0; k < P; ++k) {
    for (; q < added.size() && added[q] < std::make_pair(before.first[k], before.second[k]); ++q) push(added[q].first, added[q].second, false);
    push(before.first[k], before.second[k], old_ends[k] != ContactHistory::kNoEnds);
  }
  for (; q < added.size(); ++q) push(added[q].first, added[q].second, false);
  derive(p);
  history_.carryOver(before, first_, second_, ids_, std::move(end_slots));
  ends_.resize(endStride() * p.size());
  for (const Split& s : splits) splitEnds(p, s);
}

// Daughter 1 (at the parent's index) runs from the parent's −axis end over 2 h₁ of its core,
// daughter 2 from its +axis end over 2 h₂ (Breakage's split): the parent's core half-length is
// h₁ + h₂ + R, the cap of each daughter's new end.
void NeighborList::splitEnds(const Particles& p, const Split& s) {
  const std::size_t i = s.parent, j = s.daughter;
  double* r1 = &ends_[6 * i];
  double* r2 = &ends_[6 * j];
  const double h = p.half[i] + p.half[j] + p.radius[i];  // > 0: R is
  const double f1 = p.half[i] / h, f2 = p.half[j] / h;
  for (int d = 0; d < 3; ++d) {
    const double plus = r1[d], minus = r1[3 + d], span = plus - minus;
    r2[d] = plus;
    r2[3 + d] = plus - f2 * span;
    r1[d] = minus + f1 * span;
  }
}

void NeighborList::renumber(const Particles& p, const std::vector<std::uint32_t>& order) {
  const std::size_t n = p.size(), P = first_.size(), stride = endStride();
  if (!builtFor(p) || order.size() != n || ids_.size() != n)
    throw std::logic_error("NeighborList::renumber: the list was not built for these particles");
  std::vector<std::uint32_t> now(n);  // the new index of each old one
  for (std::uint32_t k = 0; k < n; ++k) now[order[k]] = k;
  std::vector<std::uint32_t> a(P), b(P);
  std::vector<std::uint8_t> turned(P, ContactHistory::kSameWay);
  for (std::size_t k = 0; k < P; ++k) {
    a[k] = now[first_[k]], b[k] = now[second_[k]];
    if (a[k] < b[k]) continue;
    std::swap(a[k], b[k]);
    const bool opposed = p.ax[a[k]] * p.ax[b[k]] + p.ay[a[k]] * p.ay[b[k]] + p.az[a[k]] * p.az[b[k]] < 0;
    turned[k] = opposed ? ContactHistory::kTurnedOpposed : ContactHistory::kTurned;
  }
  std::vector<std::uint32_t> from(P);  // new pair k is old pair from[k]
  std::iota(from.begin(), from.end(), 0u);
  std::sort(from.begin(), from.end(), [&](std::uint32_t u, std::uint32_t v) { return a[u] != a[v] ? a[u] < a[v] : b[u] < b[v]; });
  std::vector<std::uint8_t> turned_new(P);
  for (std::size_t k = 0; k < P; ++k) {
    first_[k] = a[from[k]], second_[k] = b[from[k]];
    turned_new[k] = turned[from[k]];
  }
  history_.reorder(from, turned_new);
  std::vector<double> ends(ends_.size());
  for (std::size_t k = 0; k < n; ++k) std::copy_n(&ends_[stride * order[k]], stride, &ends[stride * k]);
  ends_ = std::move(ends);
  derive(p);  // the ids in the new order, a new generation, the incidences to be made again
}

std::vector<std::pair<long long, long long>> NeighborList::bruteForcePairs(const Particles& p) const {
  std::vector<std::pair<long long, long long>> out;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j)
      if (withinSkin(p, i, j)) out.emplace_back(std::min(p.id[i], p.id[j]), std::max(p.id[i], p.id[j]));
  std::sort(out.begin(), out.end());
  return out;
}

void NeighborList::save(ArchiveWriter& a) const {
  a.put(builds_);
  a.put(skin_);
  a.put(built_at_);
  a.put(static_cast<long long>(apart_));
  a.put(first_);
  a.put(second_);
  history_.save(a);
  a.put(ends_);
}

void NeighborList::load(ArchiveReader& a, const Particles& p) {
  // Rebuild the derived arrays from the saved pairs, then put back the state.
  long long builds = 0, apart = 0;
  std::vector<std::uint32_t> f, s;
  std::vector<double> ends;
  a.get(builds);
  a.get(skin_);
  a.get(built_at_);
  a.get(apart);
  apart_ = static_cast<std::size_t>(apart);
  a.get(f);
  a.get(s);
  first_ = std::move(f);
  second_ = std::move(s);
  derive(p);
  history_.load(a, first_.size());
  a.get(ends);
  ends_ = std::move(ends);
  if (endStride() == 3 && ends_.size() == 6 * p.size()) {  // a checkpoint that kept both ends of each sphere
    for (std::size_t i = 0; i < p.size(); ++i) std::copy_n(&ends_[6 * i], 3, &ends_[3 * i]);
    ends_.resize(3 * p.size());
  }
  builds_ = builds;
}

void NeighborList::derive(const Particles& p) {
  static std::atomic<std::uint64_t> pair_sets{0};  // unique across lists, so no cache mistakes one for another
  generation_ = ++pair_sets;
  ids_.assign(p.id.begin(), p.id.end());
  // The incidences are made when asked for.
  start_ = {};
  incidence_ = {};
  incidence_generation_ = 0;
}

void NeighborList::ensureIncidences() {
  if (incidence_generation_ == generation_) return;
  incidence_generation_ = generation_;
  const std::size_t P = first_.size(), n = ids_.size();
  // Each particle's pairs in list order (a fixed summation order).
  start_.assign(n + 1, 0);
  for (std::size_t k = 0; k < P; ++k) {
    ++start_[first_[k] + 1];
    ++start_[second_[k] + 1];
  }
  for (std::size_t i = 0; i < n; ++i) start_[i + 1] += start_[i];
  incidence_ = std::vector<std::uint32_t>(2 * P);  // fresh: a resize would keep the largest list's capacity
  std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
  for (std::uint32_t k = 0; k < P; ++k) {
    incidence_[fill[first_[k]]++] = 2 * k;
    incidence_[fill[second_[k]]++] = 2 * k + 1;
  }
}

std::size_t NeighborList::bytes() const {
  return capacityBytes(first_, second_, start_, incidence_, ends_, ids_) + history_.bytes();
}

}  // namespace needle::dem
