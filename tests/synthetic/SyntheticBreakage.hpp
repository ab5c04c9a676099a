// A synthetic breakage experiment with known kernels, written as a dem.h5 (the DESIGN.md
// contract: /events, /histograms, /provenance) so that needle-extract can be tested before,
// and independently of, the DEM. Exact kinetic Monte Carlo: each particle breaks at rate
// A W^p exp(c AR) per unit dimensionless work; one daughter takes the length fraction y drawn
// from a normal (mean, sd) truncated to [1/AR, 1 − 1/AR] (no daughter shorter than a sphere),
// the other 1 − y. GSL's random generators throughout.
#pragma once
#include <filesystem>
#include <vector>

namespace needle::synthetic {

struct Kernel {
  double A = 0.055, p = 0.5, c = 0.5;  // S = A W^p exp(c AR) per unit W
  double mean = 0.5, sd = 0.11;        // daughter fraction
};

struct Experiment {
  std::size_t particles = 10000;
  double ar_mean = 12, ar_sd = 2;      // initial Gaussian in AR, truncated to AR >= 1
  double radius = 1e-3;                // m
  double dWdt = 2.064e-3;              // 1/s (45 RPM x 4.38e-4)
  double t_enable = 0;                 // s: breakage allowed from here; W counts from here
  std::vector<double> output_times;    // s after t_enable, increasing, first 0
  std::vector<double> edges;           // AR histogram edges
  unsigned long seed = 1;
};

struct Summary {
  std::size_t events = 0;
  std::size_t final_particles = 0;
};

Summary writeDemH5(const std::filesystem::path& path, const Experiment& e, const Kernel& k);

std::vector<double> uniformEdges(double min, double max, std::size_t classes);

}  // namespace needle::synthetic
