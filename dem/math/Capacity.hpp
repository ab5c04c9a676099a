// Bytes a set of vectors holds (their capacities): the memory accounting of particles,
// neighbour lists and wall histories reported at the end of a run.
#pragma once
#include <cstddef>
#include <vector>

namespace needle::dem {

template <class... V>
std::size_t capacityBytes(const std::vector<V>&... v) {
  return ((v.capacity() * sizeof(V)) + ... + 0);
}

}  // namespace needle::dem
