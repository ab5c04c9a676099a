// Bytes a set of vectors holds (their capacities): the memory accounting of particles,
// neighbour lists and wall histories reported at the end of a run.
#pragma once
#include <cstddef>
#include <vector>

namespace needle::dem {

template <class... V, class... A>
std::size_t capacityBytes(const std::vector<V, A>&... v) {
  return ((v.capacity() * sizeof(V)) + ... + 0);
}

}  // namespace needle::dem
