// needle-extract: breakage kernels from a DEM run (thin CLI over needle_coupling).
#include <CLI/CLI.hpp>
#include <gsl/gsl_version.h>

#include <Eigen/Core>
#include <chrono>
#include <iostream>

#include "common/app/CommandLine.hpp"
#include "common/app/GuardedMain.hpp"
#include "common/io/AtomicOutput.hpp"
#include "common/io/FilePlan.hpp"
#include "common/log/Log.hpp"
#include "coupling/app/HistogramsCommand.hpp"
#include "coupling/extraction/Extraction.hpp"

using namespace needle;
using namespace needle::coupling;

namespace {

// The class edges must increase; whether they are a subset of the histogram's is checked
// against the file.
void checkEdges(const std::vector<double>& e) {
  if (e.empty()) return;
  if (e.size() < 2) throw InputError("--class-edges: needs at least 2 edges");
  for (std::size_t i = 0; i < e.size(); ++i) {
    if (!std::isfinite(e[i])) throw InputError("--class-edges: edge " + std::to_string(i) + " is not a finite number");
    if (i > 0 && !(e[i] > e[i - 1])) throw InputError("--class-edges: edges must increase strictly (at " + std::to_string(i) + ")");
  }
}

// The sidecar's default: the output with .h5; an output that already ends in .h5 needs --sidecar.
std::filesystem::path sidecarFor(const std::filesystem::path& out) {
  if (out.extension() == ".h5")
    throw InputError("-o " + out.string() + ": the sidecar's default name (the output with .h5) is the output itself; "
                     "name the kernels .json or give --sidecar");
  return std::filesystem::path(out).replace_extension(".h5");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"needle-extract: specific breakage rates S_i and daughter distributions b_ij from a DEM's\n"
               "breakage events (paper Eqs. 6, 7, 12), fitted with GSL, written as kernels.json for needle-pbm.\n"
               "W is counted from the start of breakage; the size variable is the aspect ratio L/D.\n"
               "  needle-extract DEM.h5 -o kernels.json [options]         kernels from the DEM's breakage events\n"
               "  needle-extract histograms DATA -o kernels.json [options] kernels fitted through the PBM to size\n"
               "                                                            histograms (CSV or dem.h5; histograms --help)",
               "needle-extract"};
  std::string dem, out = "run/kernels.json", sidecar;
  ExtractionOptions o;
  double fix_c = NAN, work_max = NAN;
  int verbose = 0;
  bool quiet = false;
  app.add_option("dem", dem, "dem.h5 with /events and /histograms (required unless the histograms verb is given)");
  app.add_option("-o,--out", out, "kernels JSON (written atomically)")->capture_default_str();
  app.add_option("--sidecar", sidecar, "HDF5 with the raw tables (default: the output with .h5)");
  app.add_option("--class-edges", o.class_edges, "aspect-ratio class edges for the tables, a subset of the histogram's (default: the histogram's)")
      ->delimiter(',');
  app.add_option("--interval-outputs", o.outputs_per_interval, "histogram outputs per rate interval")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1000000}))
      ->capture_default_str();
  app.add_option("--work-min", o.work_min, "use only intervals from this W on (W from breakage start)")
      ->check(finiteIn(0, 1e12))
      ->capture_default_str();
  app.add_option("--work-max", work_max, "use only intervals up to this W")->check(finiteIn(1e-300, 1e12));
  app.add_option("--fix-c", fix_c, "fit A and p with c fixed at this value, and write that fit")->check(finiteIn(-50, 50));
  app.add_option("--min-fragment", o.min_fragment_ar, "smallest possible daughter, in AR (a sphere is 1)")
      ->check(finiteIn(0.01, 1000))
      ->capture_default_str();
  app.add_option("--min-events", o.min_events, "fewer events than this is an error (see --allow-sparse)")
      ->check(CLI::Range(0L, 1000000000L))
      ->capture_default_str();
  app.add_flag("--allow-sparse", o.allow_sparse, "write fits from too little data, flagged");
  app.add_flag("--accept-unconverged", o.accept_unconverged,
               "write a fit that did not converge or whose covariance is singular, flagged (otherwise exit 2)");
  app.add_option("--daughters", o.daughters_form, "daughter form to write: gaussian or fraction_table")
      ->check(CLI::IsMember({"gaussian", "fraction_table"}))
      ->capture_default_str();
  app.add_option("--fraction-bins", o.fraction_bins, "bins of the daughter fraction histogram (2 to 10000)")
      ->check(CLI::Range(std::size_t{2}, std::size_t{10000}))
      ->capture_default_str();
  std::string paper_reading = "interval";
  std::vector<double> paper_classes{6, 10};
  app.add_option("--rate-method", o.rate_method,
                 "the kernel's rate: ml (Poisson likelihood, exact exposures) or paper (Eq. 12 and Fig. 18's collapse and "
                 "power fit, least squares); the other is recorded beside it")
      ->check(CLI::IsMember({"ml", "paper"}))
      ->capture_default_str();
  app.add_option("--paper-reading", paper_reading,
                 "what Eq. 12's dN_i counts in the paper method: interval (breaks in the interval), net (the class's net "
                 "loss) or cumulative (breaks since breakage began)")
      ->check(CLI::IsMember({"interval", "net", "cumulative"}))
      ->capture_default_str();
  app.add_option("--paper-classes", paper_classes, "MIN,MAX: parent class centres the paper method uses (Fig. 18: 6,10)")
      ->delimiter(',')
      ->expected(2)
      ->check(finiteIn(0, 1e6))
      ->capture_default_str();
  app.add_flag("-v,--verbose", verbose, "more detail");
  app.add_flag("-q,--quiet", quiet, "warnings and errors only");
  const HistogramsCommand histograms(app);
  if (auto rc = parseCommandLine(app, argc, argv)) return *rc;
  if (histograms.chosen()) return histograms.run(argc, argv);
  if (dem.empty()) {
    std::cerr << app.get_name() << ": error: dem is required\n(see " << app.get_name() << " --help)\n";
    return kExitBadInput;
  }
  setupLogging("needle-extract", quiet ? -1 : verbose);
  removePartialOutputsOnSignal();
  return guardedMain([&] {
    const auto t0 = std::chrono::steady_clock::now();
    checkEdges(o.class_edges);
    if (!std::isnan(fix_c)) o.fixed_c = fix_c;
    o.paper_reading = parsePaperReading(paper_reading);
    if (!(paper_classes.at(1) >= paper_classes.at(0))) throw InputError("--paper-classes: MAX must not be below MIN");
    o.paper_min_ar = paper_classes[0];
    o.paper_max_ar = paper_classes[1];
    if (!std::isnan(work_max)) {
      if (!(work_max > o.work_min)) throw InputError("--work-max: must be greater than --work-min (" + std::to_string(o.work_min) + ")");
      o.work_max = work_max;
    }
    const std::filesystem::path side = sidecar.empty() ? sidecarFor(out) : std::filesystem::path(sidecar);
    FilePlan files;
    files.input(dem, "the DEM file");
    files.output(out, "the kernels JSON, -o");
    files.output(side, "the sidecar HDF5, --sidecar");
    for (const auto& p : files.check()) spdlog::warn("removed {}, left by an interrupted run", p.string());

    const DemBreakageLog log = DemBreakageLog::read(dem);
    Provenance prov("needle-extract", argc, argv);
    prov.addFileInput("dem", dem, log.provenance_json);
    if (!log.scene_sha256.empty()) prov.setNote("dem_scene_sha256", log.scene_sha256);
    prov.setLibrary("gsl", GSL_VERSION);
    prov.setLibrary("eigen", std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "." +
                                 std::to_string(EIGEN_MINOR_VERSION));
    spdlog::info("{}: {} events, {} histogram outputs, {} classes; breakage from W = {}", dem, log.events.size(),
                 log.outputs(), log.classes(), log.enabled_work);
    Extraction x = extract(log, o, prov);
    x.kernels["timing"] = {{"wall_seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()},
                           {"what", "reading dem.h5, the tables and the fits"}};
    if (x.fine.max_mismatch > 0.5)
      spdlog::warn("replaying the events does not reproduce the histograms (worst class off by {}): particles left the "
                   "classes other than by breakage", x.fine.max_mismatch);
    const RateFit& r = o.fixed_c ? x.rate_fixed_c : x.rate;
    spdlog::info("rate: S = A W^p exp(c AR), A = {:.4g} +- {:.2g}, p = {:.4g} +- {:.2g}, c = {:.4g} +- {:.2g}{} ({} events, "
                 "chi2/dof = {:.3g})", r.A, r.A_se, r.p, r.p_se, r.c, r.c_se, r.c_fixed ? " (fixed)" : "", r.events,
                 r.dof > 0 ? r.pearson_chi2 / r.dof : 0.0);
    spdlog::info("daughters: mean {:.4f} +- {:.2g}, sd {:.4f} +- {:.2g} (max. likelihood); histogram fit {:.4f}, {:.4f}",
                 x.daughters_mle.mean, x.daughters_mle.mean_se, x.daughters_mle.sd, x.daughters_mle.sd_se,
                 x.daughters_histogram.mean, x.daughters_histogram.sd);
    if (x.paper)
      spdlog::info("paper method (Eq. 12, reading {}, classes AR {}-{}): A = {:.4g} +- {:.2g}, p = {:.4g} +- {:.2g}, c = {:.4g} "
                   "+- {:.2g} ({} cells, {} with S > 0){}", paperReadingName(x.paper->reading), o.paper_min_ar,
                   o.paper_max_ar, x.paper->A, x.paper->A_se, x.paper->p, x.paper->p_se, x.paper->c, x.paper->c_se,
                   x.paper->cells.size(), x.paper->positive_cells, o.rate_method == "paper" ? ": the kernel's rate" : "");
    else
      spdlog::info("paper method not computed: {}", x.paper_error);
    for (const auto& f : r.flags) spdlog::warn("rate fit: {}", f);
    for (const auto& f : x.daughters_mle.flags) spdlog::warn("daughter fit: {}", f);
    writeSidecar(side, x, prov);
    writeKernelsJson(out, x.kernels);
    spdlog::info("wrote {} and {}", out, side.string());
    return 0;
  });
}
