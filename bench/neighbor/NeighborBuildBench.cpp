// needle-bench-neighbor: the cost of a rod neighbour-list build on a bed read from a snapshot
// (needle-dem's snapshots/*.h5), for the neighbour search's benchmark (bench/results/dem-neighbor-build.md).
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <omp.h>

#include "common/hdf5/H5File.hpp"
#include "dem/neighbor/NeighborList.hpp"
#include "dem/particles/Particles.hpp"

using namespace needle;

namespace {

dem::Particles readSnapshot(const std::string& file) {
  const h5::Reader r(file);
  const std::vector<double> pos = r.doubles("particles/position"), q = r.doubles("particles/orientation");
  const std::vector<double> radius = r.doubles("particles/radius"), length = r.doubles("particles/length");
  const std::vector<long long> id = r.integers("particles/id");
  dem::Particles p;
  for (std::size_t i = 0; i < radius.size(); ++i)
    p.add(id[i], 0, radius[i], length[i], 1000.0, {pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]},
          {q[4 * i], q[4 * i + 1], q[4 * i + 2], q[4 * i + 3]});
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Time rod neighbour-list builds on a snapshot's bed"};
  std::string snapshot;
  double skin = 0.5;
  int builds = 20, threads = 1;
  app.add_option("snapshot", snapshot, "needle-dem snapshot (.h5)")->required()->check(CLI::ExistingFile);
  app.add_option("--skin", skin, "skin, in particle diameters of the first particle");
  app.add_option("--builds", builds, "builds to time");
  app.add_option("-t,--threads", threads, "OpenMP threads");
  CLI11_PARSE(app, argc, argv);
  omp_set_num_threads(threads);
  h5::quietErrors();
  const dem::Particles p = readSnapshot(snapshot);
  dem::NeighborList list(skin * 2 * p.radius[0], 3, true);
  list.build(p);  // the first build: the histories' allocation, not timed
  const auto start = std::chrono::steady_clock::now();
  for (int b = 0; b < builds; ++b) list.build(p);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("particles %zu  pairs %zu  threads %d  build %.2f ms  (%.3f us a particle)\n", p.size(), list.pairs(), threads,
              1e3 * s / builds, 1e6 * s / builds / static_cast<double>(p.size()));
}
