// An allocator that starts a vector's storage on a cache line (64 B), for per-particle records
// of one line (the segment sums, the plane segments): from malloc, a large block starts 16 B
// past a page, so every such record straddled two lines.
#pragma once
#include <cstddef>
#include <new>
#include <vector>

namespace needle::dem {

inline constexpr std::size_t kCacheLine = 64;

template <class T>
struct CacheAligned {
  using value_type = T;
  CacheAligned() = default;
  template <class U>
  CacheAligned(const CacheAligned<U>&) {}
  T* allocate(std::size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), std::align_val_t{kCacheLine})); }
  void deallocate(T* q, std::size_t n) { ::operator delete(q, n * sizeof(T), std::align_val_t{kCacheLine}); }
  template <class U>
  bool operator==(const CacheAligned<U>&) const { return true; }
};

template <class T>
using AlignedVector = std::vector<T, CacheAligned<T>>;

}  // namespace needle::dem
