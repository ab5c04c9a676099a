// How the particle loops divide the particles among threads: contiguous ranges, the same in
// the per-particle loops (integration, zeroing, body forces, the pair sums, the rebuild check)
// and in the pair kernel (whose ranges of pairs begin at these particles), so that a particle's
// cache lines stay in the core of one thread. (The wall loops keep their static blocks of
// particles, and breakage its dynamic schedule.) Why: fetching a line another core wrote costs
// more than the loops' own work on a particle, so a thread that integrated particles whose
// positions another thread read for the neighbour-list check ran several times slower
// (bench/results/HISTORY.md, "Changes kept"). Each range's share of the work follows its
// thread's measured speed (ThreadShares).
// Which thread takes which particle never changes a result, only where work is done.
#pragma once
#include <omp.h>

#include <cstddef>
#include <utility>
#include <vector>

namespace needle::dem {

class ThreadRanges {
 public:
  // Ranges of summed work (one value per particle, ≥ 0) in proportion to `share` (one per
  // thread, summing to 1: ThreadShares), or equal for `threads` threads when it is empty.
  void balance(const std::vector<double>& work, int threads, const std::vector<double>& share = {}) {
    const std::size_t n = work.size(), T = static_cast<std::size_t>(threads);
    const bool shared = share.size() == T;
    double total = 0, before = 0;  // the shares of the ranges before the next boundary
    for (double w : work) total += w;
    begin_.assign(T + 1, n);
    begin_[0] = 0;
    range_work_.assign(T, 0.0);
    double sum = 0;
    std::size_t i = 0;
    for (std::size_t t = 1; t < T; ++t) {
      before += shared ? share[t - 1] : 1.0 / threads;
      const double target = total * before, at = sum;
      while (i < n && sum + 0.5 * work[i] < target) sum += work[i++];
      begin_[t] = i;
      range_work_[t - 1] = sum - at;
    }
    if (T > 0) range_work_[T - 1] = total - sum;
  }
  // The summed work of each range of the last balance.
  const std::vector<double>& rangeWork() const { return range_work_; }
  // Thread t's particles [first, last) of n: the balanced ranges while they were made for n
  // particles and this many threads, else an even split.
  std::pair<std::size_t, std::size_t> of(int t, int threads, std::size_t n) const {
    const std::size_t u = static_cast<std::size_t>(t);
    if (begin_.size() == static_cast<std::size_t>(threads) + 1 && begin_.back() == n) return {begin_[u], begin_[u + 1]};
    const std::size_t T = static_cast<std::size_t>(threads);
    return {n * u / T, n * (u + 1) / T};
  }

 private:
  std::vector<std::size_t> begin_;
  std::vector<double> range_work_;
};

// body(first, last) over every thread's range, on the threads of a parallel region when
// `parallel`, else once over all n particles.
template <class Body>
void forEachRange(const ThreadRanges& r, std::size_t n, bool parallel, Body&& body) {
  if (!parallel) {
    body(std::size_t{0}, n);
    return;
  }
#pragma omp parallel
  {
    const auto [first, last] = r.of(omp_get_thread_num(), omp_get_num_threads(), n);
    body(first, last);
  }
}

}  // namespace needle::dem
