// See WallPass.hpp.
#include "dem/walls/WallPass.hpp"

#include <algorithm>

#include "dem/parallel/Parallel.hpp"

namespace needle::dem {

void beginWalls(const std::vector<std::unique_ptr<Wall>>& walls, Particles& p, const MaterialTable& mt, ContactFlags flags,
                double dt, bool record) {
  for (const auto& w : walls) w->begin(p, mt, flags, dt, record);
}

// Static schedules over the same number of blocks give each thread the same blocks in every
// wall (OpenMP 5.2, §11.5.3), so a particle's contacts with all walls are added by one thread,
// in wall order: no wait is needed between the walls, and the sums are those of one wall after
// another.
void wallBlocks(const std::vector<std::unique_ptr<Wall>>& walls, std::size_t particles) {
  const std::size_t blocks = Wall::blockCount(particles);
  for (const auto& w : walls) {
#pragma omp for schedule(static) nowait
    for (std::size_t b = 0; b < blocks; ++b) w->block(b);
  }
}

std::size_t endWalls(const std::vector<std::unique_ptr<Wall>>& walls, std::vector<WallContact>* record) {
  std::size_t contacts = 0;
  for (const auto& w : walls) contacts += w->end(record);
  return contacts;
}

std::size_t applyWalls(const std::vector<std::unique_ptr<Wall>>& walls, Particles& p, const MaterialTable& mt,
                       ContactFlags flags, double dt, std::vector<WallContact>* record) {
  if (walls.empty()) return 0;
  beginWalls(walls, p, mt, flags, dt, record != nullptr);
  const std::size_t n = p.size();
  const bool costly = std::any_of(walls.begin(), walls.end(), [](const auto& w) { return w->costly(); });
#pragma omp parallel if (costly ? runParallel(n) : runParallelLight(n))
  wallBlocks(walls, n);
  return endWalls(walls, record);
}

}  // namespace needle::dem
