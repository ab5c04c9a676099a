// A barrier for the threads of one OpenMP region that waits by spinning, for the team step's
// stages (Simulation::advanceAsTeam). libgomp's barrier makes a futex_wake system call on every
// crossing, whether or not a thread sleeps (bar.c, gomp_team_barrier_wait_end). On a virtual
// machine a system call can cost a sizeable fraction of a small bed's step, and a team step
// crosses several barriers (bench/results/HISTORY.md, "Two cores at 2,000 spheres").
#pragma once
#include <atomic>
#include <thread>

#include "dem/math/CacheAligned.hpp"

namespace needle::dem {

class SpinBarrier {
 public:
  // Called by each of the region's `threads` threads; returns when all have called. The writes
  // each made before it are visible to all after (the arrivals are acquire-release, the last
  // one's release of the next generation is acquired by the waiters).
  void wait(int threads) {
    const unsigned generation = generation_.load(std::memory_order_acquire);  // cannot move on before this thread arrives
    if (arrived_.fetch_add(1, std::memory_order_acq_rel) == threads - 1) {
      arrived_.store(0, std::memory_order_relaxed);  // seen by every waiter before it leaves (the release below)
      generation_.store(generation + 1, std::memory_order_release);
      return;
    }
    // A thread the system has set aside is waited for without holding the core: after a while,
    // each look gives the core away first. (The team step does not run with more threads than
    // cores.)
    for (long spins = 0; generation_.load(std::memory_order_acquire) == generation; ++spins) {
      if (spins < kSpinsBeforeYield) pause();
      else std::this_thread::yield();
    }
  }

 private:
  // The spin-wait hint: on x86 it frees the core's shared resources while the thread waits.
  static void pause() {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  }
  static constexpr long kSpinsBeforeYield = 20000;  // about half a millisecond
  alignas(kCacheLine) std::atomic<int> arrived_{0};
  std::atomic<unsigned> generation_{0};
};

}  // namespace needle::dem
