// See NeighborList.hpp.
#include "dem/neighbor/NeighborList.hpp"

#include "dem/math/Capacity.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <stdexcept>

#include "common/errors/InputError.hpp"
#include "dem/geometry/SegmentDistance.hpp"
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

namespace {

[[noreturn]] void throwNonFinitePosition(const Particles& p) {
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!(std::isfinite(p.x[i]) && std::isfinite(p.y[i]) && std::isfinite(p.z[i])))
      throw ComputationError("particle " + std::to_string(p.id[i]) + " has a non-finite position (" + std::to_string(p.x[i]) +
                             ", " + std::to_string(p.y[i]) + ", " + std::to_string(p.z[i]) +
                             ") at a neighbour-list build: the run blew up (a time step too large for these contacts?)");
  throw ComputationError("a non-finite particle position at a neighbour-list build");
}
// The particles' centres, radii and half-lengths copied in bin order, so that the bounding-
// sphere test reads a bin's members from contiguous memory (one gather per candidate and
// quantity was most of a rod build).
struct BinnedCopy {
  std::vector<double> x, y, z, R, h;
  BinnedCopy(const Particles& p, const std::vector<std::uint32_t>& members) {
    const std::size_t n = members.size();
    x.resize(n), y.resize(n), z.resize(n), R.resize(n), h.resize(n);
    for (std::size_t q = 0; q < n; ++q) {
      const std::uint32_t j = members[q];
      x[q] = p.x[j], y[q] = p.y[j], z[q] = p.z[j], R[q] = p.radius[j], h[q] = p.half[j];
    }
  }
};

// Appends to `out` the bin members [a, b) whose bounding spheres, grown by the skin, meet
// particle i's: centre distance below R_i + R_j + skin + h_i + h_j. Compacted without branches:
// which candidates pass is unpredictable.
void appendWithinBounds(const Particles& p, std::size_t i, double skin, const BinnedCopy& B, const std::uint32_t* members,
                        std::size_t a, std::size_t b, std::vector<std::uint32_t>& flags, std::vector<std::uint32_t>& out) {
  const double cx = p.x[i], cy = p.y[i], cz = p.z[i], Ri = p.radius[i], hi = p.half[i];
  flags.resize(b - a);
  std::uint32_t* K = flags.data();  // as wide as the indices: a narrower flag would need longer vectors
  const double *X = B.x.data() + a, *Y = B.y.data() + a, *Z = B.z.data() + a, *R = B.R.data() + a, *H = B.h.data() + a;
#pragma GCC ivdep
  for (std::size_t q = 0; q < b - a; ++q) {
    const double bound = Ri + R[q] + skin + hi + H[q];
    const double dx = cx - X[q], dy = cy - Y[q], dz = cz - Z[q];
    K[q] = dx * dx + dy * dy + dz * dz < bound * bound;
  }
  std::size_t at = out.size();
  out.resize(at + (b - a));
  for (std::size_t q = 0; q < b - a; ++q) {
    out[at] = members[a + q];
    at += K[q];
  }
  out.resize(at);
}
}  // namespace

// Of the candidates j of particle i within its bounding sphere (appendWithinBounds), those whose
// cores come within R_i + R_j + skin, appended to `out` in their order: in a loop the compiler
// vectorises (the neighbour search of an agitated needle bed, rebuilt every 20 steps, spent most
// of its time testing candidates one by one). With bins as wide as the longest rod, about 85 %
// of the candidates of a rod lie beyond its bounding sphere.
void NeighborList::keepWithinSkin(const Particles& p, std::size_t i, const std::vector<std::uint32_t>& cand,
                                  std::vector<std::uint32_t>& keep, std::vector<std::uint32_t>& out, std::size_t& apart) const {
  const Vec3 ci = p.position(i), ai = p.axis(i);
  const double hi = p.half[i], Ri = p.radius[i];
  const std::size_t m = cand.size();
  keep.resize(m);
  std::uint32_t* K = keep.data();
  const std::uint32_t* J = cand.data();
  std::size_t far = 0;
#pragma GCC ivdep
  for (std::size_t q = 0; q < m; ++q) {
    const std::size_t j = J[q];
    const double touch = Ri + p.radius[j], reach = touch + skin_;
    const SegmentPair s = closestPoints(ci, ai, hi, p.position(j), p.axis(j), p.half[j]);
    const double d2 = norm2(s.p1 - s.p2);
    K[q] = d2 < reach * reach;
    far += K[q] & (d2 >= touch * touch);
  }
  apart += far;
  std::size_t at = out.size();
  out.resize(at + m);
  for (std::size_t q = 0; q < m; ++q) {
    out[at] = J[q];
    at += K[q];
  }
  out.resize(at);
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

struct NeighborList::Bins {
  long nb[3];                                // bins per axis
  std::vector<std::uint32_t> start, members;  // bin c holds members[start[c] .. start[c+1]), in index order
  std::vector<long> cell;                    // per particle: its bin
  BinnedCopy copy;                           // the members' geometry, in bin order
};

void NeighborList::build(const Particles& p, long step) {
  ++builds_;
  built_at_ = step;
  PairsBefore before{std::move(first_), std::move(second_), std::move(ids_)};  // to carry the histories over
  findPairs(p, binParticles(p));
  derive(p);
  history_.carryOver(before, first_, second_, ids_, endSlots(p));
  recordEnds(p);
}

NeighborList::Bins NeighborList::binParticles(const Particles& p) const {
  const std::size_t n = p.size();
  // Bins of edge >= the largest interaction reach (longest capsule + skin).
  double reach = 0, lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (std::size_t i = 0; i < n; ++i) {
    reach = std::max(reach, p.length[i]);
    const double c[3] = {p.x[i], p.y[i], p.z[i]};
    for (int d = 0; d < 3; ++d) {
      lo[d] = std::min(lo[d], c[d]);
      hi[d] = std::max(hi[d], c[d]);
    }
  }
  for (int d = 0; d < 3; ++d)
    if (n && !(std::isfinite(lo[d]) && std::isfinite(hi[d]))) throwNonFinitePosition(p);
  // Bins no finer than about 64 per particle: a bed that blew apart would otherwise ask for a
  // grid of its whole extent (a healthy bed has a few bins per particle, so this never binds).
  double bin = reach + skin_;
  const double max_cells = 64.0 * static_cast<double>(n) + 4096.0;
  for (;;) {
    double cells = 1;
    for (int d = 0; d < 3; ++d) cells *= std::floor((hi[d] - lo[d]) / bin) + 1;
    if (cells <= max_cells) break;
    bin *= std::max(1.01, std::cbrt(cells / max_cells));
  }
  long nb[3];
  for (int d = 0; d < 3; ++d) nb[d] = n ? std::max(1L, static_cast<long>((hi[d] - lo[d]) / bin) + 1) : 1;
  // Each bin's particles contiguous and in index order (a counting sort): walking linked lists
  // of bins was two thirds of a build on the agitated needle bed.
  const std::size_t cells = static_cast<std::size_t>(nb[0] * nb[1] * nb[2]);
  std::vector<std::uint32_t> cell_start(cells + 1, 0), members(n);
  std::vector<long> cell(n);
  for (std::size_t i = 0; i < n; ++i) {
    const long cx = std::min(nb[0] - 1, static_cast<long>((p.x[i] - lo[0]) / bin));
    const long cy = std::min(nb[1] - 1, static_cast<long>((p.y[i] - lo[1]) / bin));
    const long cz = std::min(nb[2] - 1, static_cast<long>((p.z[i] - lo[2]) / bin));
    cell[i] = (cz * nb[1] + cy) * nb[0] + cx;
    ++cell_start[static_cast<std::size_t>(cell[i]) + 1];
  }
  for (std::size_t c = 0; c < cells; ++c) cell_start[c + 1] += cell_start[c];
  {
    std::vector<std::uint32_t> fill(cell_start.begin(), cell_start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) members[fill[static_cast<std::size_t>(cell[i])]++] = static_cast<std::uint32_t>(i);
  }
  BinnedCopy copy(p, members);
  return Bins{{nb[0], nb[1], nb[2]}, std::move(cell_start), std::move(members), std::move(cell), std::move(copy)};
}

void NeighborList::findPairs(const Particles& p, const Bins& bins) {
  const std::size_t n = p.size();
  const long* nb = bins.nb;
  const std::vector<std::uint32_t>& members = bins.members;
  // Candidates particle by particle, each particle's partners sorted: the list is ordered by
  // (first, second) whatever the binning and the thread count. Threads take contiguous ranges
  // of particles and their lists are joined in order.
  // (Inside a parallel region the region below has one thread, whatever omp_get_max_threads
  // says: the work is then not divided.)
  const int threads = runParallel(n) && !omp_in_parallel() ? omp_get_max_threads() : 1;
  std::vector<std::vector<std::uint32_t>> part_first(threads), part_second(threads);
  std::vector<std::size_t> part_apart(threads, 0);
#pragma omp parallel num_threads(threads)
  {
    const int t = threads > 1 ? omp_get_thread_num() : 0;
    const std::size_t i0 = n * t / threads, i1 = n * (t + 1) / threads;
    auto& F = part_first[t];
    auto& S = part_second[t];
    std::vector<std::uint32_t> cand;
    std::vector<std::uint32_t> keep;
    std::size_t apart = 0;  // summed here, stored once: neighbouring counters share a cache line
    for (std::size_t i = i0; i < i1; ++i) {
      const std::size_t from = S.size();
      cand.clear();
      const long cell = bins.cell[i], cx = cell % nb[0], cy = (cell / nb[0]) % nb[1], cz = cell / (nb[0] * nb[1]);
      for (long dz = -1; dz <= 1; ++dz)
        for (long dy = -1; dy <= 1; ++dy)
          for (long dx = -1; dx <= 1; ++dx) {
            const long x = cx + dx, y = cy + dy, z = cz + dz;
            if (x < 0 || y < 0 || z < 0 || x >= nb[0] || y >= nb[1] || z >= nb[2]) continue;
            const std::size_t c = static_cast<std::size_t>((z * nb[1] + y) * nb[0] + x);
            const std::uint32_t *first = members.data() + bins.start[c], *last = members.data() + bins.start[c + 1];
            const std::size_t a = static_cast<std::size_t>(std::upper_bound(first, last, static_cast<std::uint32_t>(i)) - members.data());
            appendWithinBounds(p, i, skin_, bins.copy, members.data(), a, bins.start[c + 1], keep, cand);  // j > i
          }
      keepWithinSkin(p, i, cand, keep, S, apart);
      std::sort(S.begin() + static_cast<long>(from), S.end());
      F.resize(S.size(), static_cast<std::uint32_t>(i));
    }
    part_apart[t] = apart;
  }
  std::size_t P = 0;
  for (const auto& S : part_second) P += S.size();
  apart_ = 0;
  for (std::size_t a : part_apart) apart_ += a;
  first_ = {};  // fresh, so that they hold no more than this build's pairs
  second_ = {};
  first_.reserve(P);
  second_.reserve(P);
  for (int t = 0; t < threads; ++t) {
    first_.insert(first_.end(), part_first[t].begin(), part_first[t].end());
    second_.insert(second_.end(), part_second[t].begin(), part_second[t].end());
  }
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
