// DEM breakage log -> breakage kernels: the per-interval rate tables (paper Eqs. 6 and 12),
// the daughter tables (Eq. 7), the fits, and the kernels.json that needle-pbm reads.
#pragma once
#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>
#include <string>

#include "common/provenance/Provenance.hpp"
#include "coupling/fit/DaughterFit.hpp"
#include "coupling/fit/RateFit.hpp"
#include "coupling/occupancy/ClassOccupancy.hpp"
#include "coupling/paperfit/PaperRateFit.hpp"

namespace needle::coupling {

struct ExtractionOptions {
  std::vector<double> class_edges;          // tables; empty: the histogram's classes
  std::size_t outputs_per_interval = 1;
  double work_min = 0, work_max = std::numeric_limits<double>::infinity();
  std::optional<double> fixed_c;            // make the fixed-c fit the kernel's rate
  double reference_c = 0.5;                 // the c of the fixed-c fit when none is given (paper)
  double min_fragment_ar = 1.0;             // a sphere
  long min_events = 30;
  bool allow_sparse = false;
  bool accept_unconverged = false;          // write a fit that did not converge or has no errors, flagged
  std::string daughters_form = "gaussian";  // or "fraction_table"
  // Odd and prime: 0.5 is a bin centre and no cut on a lattice k/n (planes at a fixed spacing,
  // n not a multiple of 11) falls on a bin edge, which would make the histogram spiky.
  std::size_t fraction_bins = 11;
  // The paper's own method (coupling/paperfit), computed beside the likelihood fit; "paper"
  // makes it the kernel's rate.
  std::string rate_method = "ml";
  PaperReading paper_reading = PaperReading::interval;
  double paper_min_ar = 6, paper_max_ar = 10;
};

struct Extraction {
  Occupancy fine;    // on the histogram's classes: what the rate is fitted on
  Occupancy tables;  // on the analysis classes: S_i, b_ij
  RateFit rate, rate_fixed_c;
  GaussianFit daughters_mle, daughters_histogram;
  FractionHistogram fractions;
  std::optional<PaperRateFit> paper;  // absent when it could not be computed: paper_error says why
  std::string paper_error;
  nlohmann::json kernels;  // needlebreak.kernels/1
};

// Throws InputError when a fit written as the kernels did not converge or cannot give standard
// errors, unless options.accept_unconverged (then the fit records carry "accepted_unconverged").
Extraction extract(const DemBreakageLog& log, const ExtractionOptions& options, const Provenance& provenance);

// Why the fits that make the kernels cannot be trusted (empty: they can).
std::vector<std::string> fitFailures(const RateFit& rate, const GaussianFit* daughters);

void writeKernelsJson(const std::filesystem::path& path, const nlohmann::json& kernels);
void writeSidecar(const std::filesystem::path& path, const Extraction& x, const Provenance& provenance);

}  // namespace needle::coupling
