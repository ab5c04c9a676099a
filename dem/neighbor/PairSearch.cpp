// See PairSearch.hpp. Each pair is looked for from its particle of the larger reach r = R + h
// (ties: the larger index), within 2 r + skin of that particle's centre: a rod looks as far as
// its own length, not the longest rod's. The candidates come from rows of bins, each row one
// contiguous run of members, and pass a bounding-sphere test, two point-to-segment tests and then
// the exact segment distance, each in a loop the compiler vectorises.
#include "dem/neighbor/PairSearch.hpp"

#include <algorithm>
#include <cmath>

#include "common/errors/InputError.hpp"
#include "dem/geometry/SegmentDistance.hpp"
#include "dem/parallel/Parallel.hpp"

namespace needle::dem {

namespace {

[[noreturn]] void throwNonFinitePosition(const Particles& p) {
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!(std::isfinite(p.x[i]) && std::isfinite(p.y[i]) && std::isfinite(p.z[i])))
      throw ComputationError("particle " + std::to_string(p.id[i]) + " has a non-finite position (" + std::to_string(p.x[i]) +
                             ", " + std::to_string(p.y[i]) + ", " + std::to_string(p.z[i]) +
                             ") at a neighbour-list build: the run blew up (a time step too large for these contacts?)");
  throw ComputationError("a non-finite particle position at a neighbour-list build");
}

// The particles sorted into bins by their centres, each bin's members contiguous and in index
// order, with their centres and reaches copied in that order (the bounding-sphere test then reads
// contiguous memory: one gather per candidate and quantity was most of a rod build).
struct Bins {
  double lo[3] = {0, 0, 0}, edge = 1;         // the grid's origin and bin edge, m
  long nb[3] = {1, 1, 1};                     // bins per axis
  std::vector<std::uint32_t> start, members;  // bin c holds members[start[c] .. start[c+1])
  std::vector<double> x, y, z, reach;         // of members[q]: centre and R + h, m
  // The bin along axis d of coordinate c: monotone in c, so the bins from index(c − ρ) to
  // index(c + ρ) hold every centre within ρ of c.
  long index(int d, double c) const { return std::clamp(static_cast<long>((c - lo[d]) / edge), 0L, nb[d] - 1); }
  // How far c lies outside bin k along axis d (0 inside).
  double gap(int d, long k, double c) const {
    const double from = lo[d] + static_cast<double>(k) * edge;
    return std::max({0.0, from - c, c - (from + edge)});
  }
};

// Bins of a kBinsPerSearchRadius-th of the mean search radius 2 r + skin: finer bins cut the rows
// closer to each particle's sphere but cost more rows (bench/results/dem-neighbor-build.md).
constexpr double kBinsPerSearchRadius = 1;

Bins binParticles(const Particles& p, double skin) {
  const std::size_t n = p.size();
  Bins bins;
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY}, radius_sum = 0;
  for (std::size_t i = 0; i < n; ++i) {
    radius_sum += 2 * (p.radius[i] + p.half[i]) + skin;
    const double c[3] = {p.x[i], p.y[i], p.z[i]};
    for (int d = 0; d < 3; ++d) lo[d] = std::min(lo[d], c[d]), hi[d] = std::max(hi[d], c[d]);
  }
  if (n == 0) return bins;
  for (int d = 0; d < 3; ++d)
    if (!(std::isfinite(lo[d]) && std::isfinite(hi[d]))) throwNonFinitePosition(p);
  // No finer than about 64 bins per particle: a bed that blew apart would otherwise ask for a grid
  // of its whole extent (a healthy bed has a few particles per bin, so this never binds).
  double edge = radius_sum / static_cast<double>(n) / kBinsPerSearchRadius;
  const double max_cells = 64.0 * static_cast<double>(n) + 4096.0;
  for (;;) {
    double cells = 1;
    for (int d = 0; d < 3; ++d) cells *= std::floor((hi[d] - lo[d]) / edge) + 1;
    if (cells <= max_cells) break;
    edge *= std::max(1.01, std::cbrt(cells / max_cells));
  }
  bins.edge = edge;
  for (int d = 0; d < 3; ++d) bins.lo[d] = lo[d], bins.nb[d] = std::max(1L, static_cast<long>((hi[d] - lo[d]) / edge) + 1);
  // A counting sort: walking linked lists of bins was two thirds of a build on the needle bed.
  const std::size_t cells = static_cast<std::size_t>(bins.nb[0] * bins.nb[1] * bins.nb[2]);
  bins.start.assign(cells + 1, 0);
  std::vector<std::size_t> cell(n);
  for (std::size_t i = 0; i < n; ++i) {
    cell[i] = static_cast<std::size_t>((bins.index(2, p.z[i]) * bins.nb[1] + bins.index(1, p.y[i])) * bins.nb[0] + bins.index(0, p.x[i]));
    ++bins.start[cell[i] + 1];
  }
  for (std::size_t c = 0; c < cells; ++c) bins.start[c + 1] += bins.start[c];
  std::vector<std::uint32_t> fill(bins.start.begin(), bins.start.end() - 1);
  bins.members.resize(n);
  for (std::size_t i = 0; i < n; ++i) bins.members[fill[cell[i]]++] = static_cast<std::uint32_t>(i);
  bins.x.resize(n), bins.y.resize(n), bins.z.resize(n), bins.reach.resize(n);
  for (std::size_t q = 0; q < n; ++q) {
    const std::uint32_t j = bins.members[q];
    bins.x[q] = p.x[j], bins.y[q] = p.y[j], bins.z[q] = p.z[j], bins.reach[q] = p.radius[j] + p.half[j];
  }
  return bins;
}

// A list of indices that only grows its storage: filled by a branch-free compaction (which writes
// every candidate and advances past those kept), it would otherwise zero its new end each time.
struct IndexBuffer {
  std::vector<std::uint32_t> v;
  std::size_t size = 0;
  std::uint32_t* room(std::size_t more) {
    if (v.size() < size + more) v.resize(std::max(2 * v.size(), size + more));
    return v.data() + size;
  }
};

// Appends to `out` the members q in [a, b) that particle i (reach ri) looks for, reach below its
// own (ties: index below i), whose bounding spheres grown by the skin meet i's: centre distance
// below r_i + r_j + skin (with a margin of 1e-12 of it, so that no rounding drops a pair the exact
// test keeps). Compacted without branches: which candidates pass is unpredictable.
void appendWithinBounds(std::uint32_t i, double cx, double cy, double cz, double ri, double skin, const Bins& B, std::size_t a,
                        std::size_t b, IndexBuffer& flags, IndexBuffer& out) {
  const std::size_t m = b - a;
  std::uint32_t* K = flags.room(m);  // as wide as the indices: a narrower flag would need longer vectors
  const double *X = B.x.data() + a, *Y = B.y.data() + a, *Z = B.z.data() + a, *R = B.reach.data() + a;
  const std::uint32_t* J = B.members.data() + a;
#pragma GCC ivdep
  for (std::size_t q = 0; q < m; ++q) {
    const double bound = (ri + R[q] + skin) * (1 + 1e-12);
    const double dx = cx - X[q], dy = cy - Y[q], dz = cz - Z[q];
    const bool looked_for = (R[q] < ri) | ((R[q] == ri) & (J[q] < i));
    K[q] = looked_for & (dx * dx + dy * dy + dz * dz < bound * bound);
  }
  std::uint32_t* o = out.room(m);
  std::size_t at = 0;
  for (std::size_t q = 0; q < m; ++q) {
    o[at] = J[q];
    at += K[q];
  }
  out.size += at;
}

// The candidates of particle i: from the rows of bins within 2 r_i + skin, each row cut to the
// chord of that sphere.
void appendCandidates(const Particles& p, std::uint32_t i, double skin, const Bins& bins, IndexBuffer& flags, IndexBuffer& cand) {
  const double c[3] = {p.x[i], p.y[i], p.z[i]}, ri = p.radius[i] + p.half[i];
  const double rho = (2 * ri + skin) * (1 + 1e-9);  // with a margin for the rounding of the bins' bounds
  const long z0 = bins.index(2, c[2] - rho), z1 = bins.index(2, c[2] + rho);
  const long y0 = bins.index(1, c[1] - rho), y1 = bins.index(1, c[1] + rho);
  for (long z = z0; z <= z1; ++z) {
    const double gz = bins.gap(2, z, c[2]);
    for (long y = y0; y <= y1; ++y) {
      const double gy = bins.gap(1, y, c[1]), left = rho * rho - gy * gy - gz * gz;
      if (left < 0) continue;
      const double w = std::sqrt(left);
      const std::size_t row = static_cast<std::size_t>((z * bins.nb[1] + y) * bins.nb[0]);
      const std::size_t a = bins.start[row + static_cast<std::size_t>(bins.index(0, c[0] - w))];
      const std::size_t b = bins.start[row + static_cast<std::size_t>(bins.index(0, c[0] + w)) + 1];
      appendWithinBounds(i, c[0], c[1], c[2], ri, skin, bins, a, b, flags, cand);
    }
  }
}

// Of particle i's candidates, those whose centre lies within R_i + R_j + skin + h_j of i's core
// and whose core comes within R_i + R_j + skin + h_i of i's centre: necessary, as every point of a
// core lies within h of its centre, and on the needle bed they keep a third of the candidates
// that the bounding spheres pass, at a point-to-segment distance each. Compacted into `near`.
void keepNearCores(const Particles& p, std::uint32_t i, double skin, const IndexBuffer& cand, IndexBuffer& flags,
                   IndexBuffer& near) {
  const double cx = p.x[i], cy = p.y[i], cz = p.z[i], ax = p.ax[i], ay = p.ay[i], az = p.az[i], hi = p.half[i], Ri = p.radius[i];
  const std::size_t m = cand.size;
  std::uint32_t* K = flags.room(m);
  const std::uint32_t* J = cand.v.data();
#pragma GCC ivdep
  for (std::size_t q = 0; q < m; ++q) {
    const std::size_t j = J[q];
    const double dx = p.x[j] - cx, dy = p.y[j] - cy, dz = p.z[j] - cz, hj = p.half[j];
    const double reach = (Ri + p.radius[j] + skin) * (1 + 1e-12);  // the margin: see appendWithinBounds
    const double si = std::clamp(dx * ax + dy * ay + dz * az, -hi, hi);  // j's centre on i's core
    const double ex = dx - si * ax, ey = dy - si * ay, ez = dz - si * az;
    const double sj = std::clamp(-(dx * p.ax[j] + dy * p.ay[j] + dz * p.az[j]), -hj, hj);  // i's centre on j's core
    const double fx = dx + sj * p.ax[j], fy = dy + sj * p.ay[j], fz = dz + sj * p.az[j];
    const double to_i = reach + hj, to_j = reach + hi;
    K[q] = (ex * ex + ey * ey + ez * ez < to_i * to_i) & (fx * fx + fy * fy + fz * fz < to_j * to_j);
  }
  near.size = 0;
  std::uint32_t* o = near.room(m);
  std::size_t at = 0;
  for (std::size_t q = 0; q < m; ++q) {
    o[at] = J[q];
    at += K[q];
  }
  near.size = at;
}

// Of those, the ones whose cores come within R_i + R_j + skin, appended to the pairs as (smaller
// index, larger): the segment distance is taken with the smaller index first, as the list's order
// has it, so a pair's test rounds the same whichever particle looked for it.
// (apart: += the kept pairs whose capsules do not touch.)
void keepWithinSkin(const Particles& p, std::uint32_t i, double skin, const IndexBuffer& near, IndexBuffer& flags,
                    std::vector<std::uint32_t>& first, std::vector<std::uint32_t>& second, std::size_t& apart) {
  const double cx = p.x[i], cy = p.y[i], cz = p.z[i], ax = p.ax[i], ay = p.ay[i], az = p.az[i], hi = p.half[i], Ri = p.radius[i];
  const std::size_t m = near.size;
  std::uint32_t* K = flags.room(m);
  const std::uint32_t* J = near.v.data();
  std::size_t far = 0;
#pragma GCC ivdep
  for (std::size_t q = 0; q < m; ++q) {
    const std::size_t j = J[q];
    const double touch = Ri + p.radius[j], reach = touch + skin;
    const bool i_first = i < j;
    const Vec3 c1{i_first ? cx : p.x[j], i_first ? cy : p.y[j], i_first ? cz : p.z[j]};
    const Vec3 a1{i_first ? ax : p.ax[j], i_first ? ay : p.ay[j], i_first ? az : p.az[j]};
    const Vec3 c2{i_first ? p.x[j] : cx, i_first ? p.y[j] : cy, i_first ? p.z[j] : cz};
    const Vec3 a2{i_first ? p.ax[j] : ax, i_first ? p.ay[j] : ay, i_first ? p.az[j] : az};
    const SegmentPair s = closestPoints(c1, a1, i_first ? hi : p.half[j], c2, a2, i_first ? p.half[j] : hi);
    const double d2 = norm2(s.p1 - s.p2);
    K[q] = d2 < reach * reach;
    far += K[q] & (d2 >= touch * touch);
  }
  apart += far;
  for (std::size_t q = 0; q < m; ++q)
    if (K[q]) first.push_back(std::min<std::uint32_t>(i, J[q])), second.push_back(std::max<std::uint32_t>(i, J[q]));
}

// The pairs found by the threads, put in (first, second) order: a counting sort on first, then
// each particle's partners sorted.
PairsWithinSkin ordered(std::size_t n, const std::vector<std::vector<std::uint32_t>>& first,
                        const std::vector<std::vector<std::uint32_t>>& second) {
  PairsWithinSkin out;
  std::vector<std::uint32_t> start(n + 1, 0);
  for (const auto& F : first)
    for (std::uint32_t f : F) ++start[f + 1];
  for (std::size_t i = 0; i < n; ++i) start[i + 1] += start[i];
  out.first.resize(start[n]), out.second.resize(start[n]);
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  for (std::size_t t = 0; t < first.size(); ++t)
    for (std::size_t k = 0; k < first[t].size(); ++k) {
      const std::uint32_t at = fill[first[t][k]]++;
      out.first[at] = first[t][k], out.second[at] = second[t][k];
    }
  for (std::size_t i = 0; i < n; ++i) std::sort(out.second.begin() + start[i], out.second.begin() + start[i + 1]);
  return out;
}

}  // namespace

PairsWithinSkin pairsWithinSkin(const Particles& p, double skin) {
  const std::size_t n = p.size();
  const Bins bins = binParticles(p, skin);
  // (Inside a parallel region the region below has one thread, whatever omp_get_max_threads
  // says: the work is then not divided.)
  const int threads = runParallel(n) && !omp_in_parallel() ? omp_get_max_threads() : 1;
  std::vector<std::vector<std::uint32_t>> first(threads), second(threads);
  std::vector<std::size_t> apart(threads, 0);
#pragma omp parallel num_threads(threads)
  {
    const int t = threads > 1 ? omp_get_thread_num() : 0;
    IndexBuffer cand, near, flags;
    std::size_t far = 0;  // summed here, stored once: neighbouring counters share a cache line
    // In chunks taken as threads come free: a long rod looks farther than a short one, and the
    // pairs are put in order afterwards, whichever thread found them.
#pragma omp for schedule(dynamic, 512)
    for (std::size_t i = 0; i < n; ++i) {
      cand.size = 0;
      appendCandidates(p, static_cast<std::uint32_t>(i), skin, bins, flags, cand);
      keepNearCores(p, static_cast<std::uint32_t>(i), skin, cand, flags, near);
      keepWithinSkin(p, static_cast<std::uint32_t>(i), skin, near, flags, first[t], second[t], far);
    }
    apart[t] = far;
  }
  PairsWithinSkin out = ordered(n, first, second);
  for (std::size_t a : apart) out.apart += a;
  return out;
}

}  // namespace needle::dem
