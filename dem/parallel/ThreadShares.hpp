// Each thread's share of the particle loops' work (ThreadRanges), adapted to how fast the thread
// got through its last share: the cores of a virtual machine need not run at the same speed
// (nor keep the same one: bench/results/HISTORY.md), and a step waits for the slower thread.
// As LAMMPS' balancing weighs its processors by their measured time (`weight time`), the
// shares follow each thread's time in the pair kernel (most of a step's work). The ranges are
// remade from them at neighbour-list rebuilds, and every few hundred steps when the shares have
// moved; which thread takes which particle never changes a result (ThreadRanges).
#pragma once
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "dem/math/CacheAligned.hpp"

namespace needle::dem {

class ThreadShares {
 public:
  // Thread t's time in its range, from construction to destruction (one slot per thread, each on
  // its own cache line: the threads write them at the same time). The thread's CPU time, not the
  // wall clock: a thread the kernel sets aside for another process for a while is not slow, and
  // taking work from it would slow every step it is not set aside (with another process
  // spinning on one core part of the time, shares from the wall clock made the pair phase
  // slower than even ranges: bench/results/HISTORY.md).
  class Clock {
   public:
    Clock(ThreadShares* s, int t) : s_(s), t_(t), t0_(s ? now() : 0.0) {}
    ~Clock() {
      if (s_) s_->add(t_, now() - t0_);
    }
    Clock(const Clock&) = delete;
    Clock& operator=(const Clock&) = delete;

   private:
    static double now() {
      timespec ts{};
      clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
      return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
    }
    ThreadShares* s_;
    int t_;
    double t0_;
  };

  // Thread t spent `seconds` more in its range (what Clock adds; ignored for a thread not counted).
  void add(int t, double seconds) {
    if (t >= 0 && static_cast<std::size_t>(t) < seconds_.size() / kSlot) seconds_[kSlot * static_cast<std::size_t>(t)] += seconds;
  }
  // Takes the clocks since the last call, for ranges that held `range_work` each
  // (ThreadRanges::rangeWork, the same every call in between), and restarts them. A thread's speed
  // is its range's work over its time; the new share is the mean of the old and of the share in
  // proportion to the speeds (the noise of one interval settles within a few), kept within half
  // and one and a half of an even share. True when the shares have moved by more than 1 % of an
  // even share since the last time it said so (or are new): the ranges are worth remaking.
  bool update(const std::vector<double>& range_work, int threads) {
    const std::size_t T = static_cast<std::size_t>(threads);
    const double even = 1.0 / threads;
    bool moved = false;
    if (share_.size() != T) share_.assign(T, even), told_ = share_, moved = true;
    if (range_work.size() == T && seconds_.size() == kSlot * T) {
      std::vector<double> speed(T);
      double total = 0;
      bool timed = true;
      for (std::size_t t = 0; t < T; ++t) {
        timed = timed && seconds_[kSlot * t] > 0 && range_work[t] > 0;
        speed[t] = timed ? range_work[t] / seconds_[kSlot * t] : 0.0;
        total += speed[t];
      }
      if (timed) {
        double sum = 0;
        for (std::size_t t = 0; t < T; ++t) {
          share_[t] = std::clamp(0.5 * share_[t] + 0.5 * speed[t] / total, 0.5 * even, 1.5 * even);
          sum += share_[t];
        }
        for (std::size_t t = 0; t < T; ++t) {
          share_[t] /= sum;
          moved = moved || std::abs(share_[t] - told_[t]) > 0.01 * even;
        }
      }
    }
    if (moved) told_ = share_;
    seconds_.assign(kSlot * T, 0.0);
    return moved;
  }
  const std::vector<double>& shares() const { return share_; }

 private:
  static constexpr std::size_t kSlot = kCacheLine / sizeof(double);
  AlignedVector<double> seconds_;  // per thread, at kSlot × t
  std::vector<double> share_;
  std::vector<double> told_;  // the shares of the last update that returned true
};

}  // namespace needle::dem
