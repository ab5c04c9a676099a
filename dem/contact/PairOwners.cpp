// See PairForces.hpp (PairOwners): which thread's range computes which pairs.
#include <algorithm>

#include "dem/contact/PairForces.hpp"

namespace needle::dem {

void PairOwners::assign(const NeighborList& nl, std::size_t particles, std::size_t batch, int threads, const ThreadRanges& ranges) {
  const std::size_t P = nl.pairs(), batches = (P + batch - 1) / batch;
  // Range t starts at the batch nearest the first pair of thread t's particles (ThreadRanges):
  // the particles whose sums a range adds are then those the same thread zeroes, integrates and
  // checks in the other particle loops, and their cache lines stay in its core.
  start.assign(threads + 1, P);
  start[0] = 0;
  for (int t = 1; t < threads; ++t) {
    const std::size_t i0 = ranges.of(t, threads, particles).first;
    const std::size_t k0 = std::lower_bound(nl.first_.begin(), nl.first_.end(), i0) - nl.first_.begin();
    start[t] = std::max(start[t - 1], std::min(batches, (k0 + batch / 2) / batch) * batch);
    start[t] = std::min(start[t], P);
  }
  auto rangeOf = [&](std::size_t k) {
    return static_cast<std::int32_t>(std::upper_bound(start.begin(), start.end(), k) - start.begin() - 1);
  };
  owner.assign(particles, -1);
  late.clear();
  generation = nl.generation();
  for (std::size_t i = 0; i < particles; ++i) {
    if (nl.start_[i] == nl.start_[i + 1]) continue;
    // Incidences are in pair order: the first and the last pair of the particle.
    owner[i] = rangeOf(nl.incidence_[nl.start_[i]] >> 1);
    if (rangeOf(nl.incidence_[nl.start_[i + 1] - 1] >> 1) != owner[i]) late.push_back(static_cast<std::uint32_t>(i));
  }
  place.assign(P, kNone);
  stored = 0;
  for (int t = 0; t < threads; ++t)
    for (std::size_t k = start[t]; k < start[t + 1]; ++k)
      if (owner[nl.first_[k]] != t || owner[nl.second_[k]] != t) place[k] = static_cast<std::uint32_t>(stored++);
}


}  // namespace needle::dem
