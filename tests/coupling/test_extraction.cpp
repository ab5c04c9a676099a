// needle-extract against synthetic breakage with known kernels (tests/synthetic): the fits
// recover the parameters within three standard errors, the errors shrink as 1/sqrt(events),
// the tables conserve what they should, sparse data is refused or flagged, and the extracted
// kernels carried through needle-pbm reproduce the synthetic population's evolution.
#include <catch2/catch.hpp>

#include <filesystem>

#include "common/errors/InputError.hpp"
#include "coupling/extraction/Extraction.hpp"
#include "pbm/run/PbmRun.hpp"
#include "synthetic/SyntheticBreakage.hpp"

namespace fs = std::filesystem;
using namespace needle;
using namespace needle::coupling;

namespace {

synthetic::Experiment experiment(std::size_t particles, unsigned long seed) {
  synthetic::Experiment e;
  e.particles = particles;
  e.seed = seed;
  e.edges = synthetic::uniformEdges(0.5, 20.5, 200);  // AR classes of width 0.1
  for (int k = 0; k <= 30; ++k) e.output_times.push_back(25.0 * k);  // W from 0 to 1.55
  return e;
}

fs::path demFile(const std::string& name, const synthetic::Experiment& e, const synthetic::Kernel& k) {
  const fs::path p = fs::temp_directory_path() / "needle-extract-tests" / (name + ".h5");
  fs::remove(p);
  synthetic::writeDemH5(p, e, k);
  return p;
}

Extraction run(const fs::path& dem, ExtractionOptions o = {}) {
  const char* argv[] = {"test"};
  return extract(DemBreakageLog::read(dem), o, Provenance("test", 1, argv));
}

}  // namespace

TEST_CASE("fits recover the synthetic kernels within three standard errors", "[coupling][oracle]") {
  const synthetic::Kernel truth;  // A 0.055, p 0.5, c 0.5, daughters 0.5 +- 0.11
  const Extraction x = run(demFile("recover", experiment(20000, 11), truth));
  CHECK(x.fine.max_mismatch == 0.0);  // replaying the events reproduces every histogram
  const RateFit& r = x.rate;
  INFO("A " << r.A << " +- " << r.A_se << ", p " << r.p << " +- " << r.p_se << ", c " << r.c << " +- " << r.c_se
            << ", events " << r.events << ", chi2/dof " << r.pearson_chi2 / r.dof);
  REQUIRE(r.converged);
  CHECK(r.events > 50000);
  CHECK(std::abs(r.A - truth.A) < 3 * r.A_se);
  CHECK(std::abs(r.p - truth.p) < 3 * r.p_se);
  CHECK(std::abs(r.c - truth.c) < 3 * r.c_se);
  CHECK(r.pearson_chi2 / r.dof == Approx(1.0).margin(0.1));  // Poisson counts: no overdispersion
  CHECK(r.flags.empty());
  const RateFit& f = x.rate_fixed_c;
  CHECK(f.c == 0.5);
  CHECK(std::abs(f.A - truth.A) < 3 * f.A_se);
  CHECK(std::abs(f.p - truth.p) < 3 * f.p_se);
  CHECK(f.A_se < r.A_se);  // fixing c removes its correlation with A
  const GaussianFit& g = x.daughters_mle;
  INFO("daughters " << g.mean << " +- " << g.mean_se << ", " << g.sd << " +- " << g.sd_se);
  CHECK(std::abs(g.mean - truth.mean) < 3 * g.mean_se);
  CHECK(std::abs(g.sd - truth.sd) < 3 * g.sd_se);
  // The histogram of both daughters is symmetric about 0.5 by construction.
  CHECK(x.daughters_histogram.mean == Approx(0.5).margin(1e-3));
  CHECK(x.daughters_histogram.sd == Approx(truth.sd).epsilon(0.05));
}

TEST_CASE("standard errors shrink as one over the square root of the events", "[coupling][oracle]") {
  const synthetic::Kernel truth;
  const Extraction small = run(demFile("small", experiment(4000, 5), truth));
  const Extraction large = run(demFile("large", experiment(16000, 6), truth));
  const double events = static_cast<double>(large.rate.events) / small.rate.events;
  INFO("events " << small.rate.events << " -> " << large.rate.events);
  CHECK(events == Approx(4.0).epsilon(0.1));
  CHECK(small.rate.A_se / large.rate.A_se == Approx(std::sqrt(events)).epsilon(0.15));
  CHECK(small.rate.p_se / large.rate.p_se == Approx(std::sqrt(events)).epsilon(0.15));
  CHECK(small.daughters_mle.sd_se / large.daughters_mle.sd_se ==
        Approx(std::sqrt(static_cast<double>(large.daughters_mle.events) / small.daughters_mle.events)).epsilon(0.15));
}

TEST_CASE("tables: b_ij columns sum to 2, empty classes and eventless intervals are NaN-free in the fit", "[coupling]") {
  const synthetic::Kernel truth;
  ExtractionOptions o;
  o.class_edges = synthetic::uniformEdges(0.5, 20.5, 20);  // integer AR classes, the paper's
  const Extraction x = run(demFile("tables", experiment(5000, 3), truth), o);
  const std::size_t C = x.tables.classes();
  REQUIRE(C == 20);
  for (std::size_t j = 0; j < C; ++j) {
    double events = 0, daughters = 0;
    for (std::size_t m = 0; m < x.tables.intervals(); ++m) events += x.tables.events[x.tables.at(m, j)];
    for (std::size_t i = 0; i < C; ++i) daughters += x.tables.daughters[i * C + j];
    CHECK(daughters == 2 * events);  // every daughter of a parent inside the grid lands inside it
  }
  // Classes above the initial distribution hold no particles: zero exposure, never a rate.
  CHECK(x.tables.exposure_W[x.tables.at(0, 19)] == 0.0);
  // Late intervals have classes with particles but no events; the fit used them as zeros.
  std::size_t eventless = 0;
  for (std::size_t m = 0; m < x.fine.intervals(); ++m)
    for (std::size_t c = 0; c < x.fine.classes(); ++c)
      eventless += x.fine.exposure_W[x.fine.at(m, c)] > 0 && x.fine.events[x.fine.at(m, c)] == 0 ? 1 : 0;
  CHECK(eventless > 100);
  CHECK(std::isfinite(x.rate.A));
}

TEST_CASE("too little data is refused, or fitted and flagged on request", "[coupling]") {
  synthetic::Experiment e = experiment(5, 2);
  e.ar_mean = 3.0;
  e.ar_sd = 0.01;
  e.output_times = {0, 100, 200};
  synthetic::Kernel k;
  k.A = 2.0;
  const fs::path dem = demFile("sparse", e, k);
  const auto log = DemBreakageLog::read(dem);
  INFO(log.events.size() << " events");
  REQUIRE(log.events.size() >= 1);
  REQUIRE(log.events.size() < 30);
  CHECK_THROWS_WITH(run(dem), Catch::Contains("too little data") && Catch::Contains("--allow-sparse"));
  ExtractionOptions o;
  o.allow_sparse = true;
  o.fixed_c = 0.5;
  const Extraction x = run(dem, o);
  CHECK_FALSE(x.rate_fixed_c.flags.empty());
  CHECK_FALSE(x.kernels["rate"]["fit"]["flags"].empty());
}

TEST_CASE("a window with no breakage events is an error, not a zero rate", "[coupling]") {
  synthetic::Kernel k;
  k.A = 1e-12;  // nothing breaks
  const fs::path dem = demFile("none", experiment(200, 9), k);
  ExtractionOptions o;
  o.allow_sparse = true;
  CHECK_THROWS_WITH(run(dem, o), Catch::Contains("no breakage events"));
}

TEST_CASE("round trip: synthetic population -> extract -> needle-pbm reproduces its evolution", "[coupling][oracle]") {
  const synthetic::Kernel truth;
  const synthetic::Experiment e = experiment(20000, 21);
  const fs::path dem = demFile("roundtrip", e, truth);
  const Extraction x = run(dem);
  const auto kernels = pbm::KernelsFile::fromJson(x.kernels, "extracted");
  nlohmann::json run_json = {
      {"grid", {{"variable", "aspect_ratio"}, {"spacing", "edges"}, {"edges", e.edges}}},
      {"initial", {{"form", "hdf5_histogram"}, {"file", dem.string()}, {"dataset", "/histograms/counts"}, {"row", 0},
                   {"edges_dataset", "/histograms/edges"}}},
      {"operating", {{"omega_rad_s", e.dWdt}, {"sigma_lid_over_sigma_y", 1.0}}},
      {"output", {{"times", e.output_times}}},
      {"solver", {{"rtol", 1e-6}}}};
  const auto cfg = pbm::RunConfig::fromJson(run_json, "roundtrip-run.json", dem.parent_path());
  const auto model = pbm::buildModel(cfg, kernels);
  const auto result = pbm::solvePbm(model, cfg.initial.N, cfg.times, {}, cfg.solver);
  const auto log = DemBreakageLog::read(dem);
  // The synthetic population's statistical noise in its mean is ~sd/sqrt(N) ~ 0.1 %; the
  // fitted kernels carry ~1 % uncertainty in A. Allow 1 % in the mean and 2 % in the number.
  double worst = 0;
  for (std::size_t k = 0; k < log.outputs(); ++k) {
    double m0 = 0, m1 = 0;
    for (std::size_t c = 0; c < log.classes(); ++c) {
      m0 += log.count(k, c);
      m1 += log.count(k, c) * cfg.grid.pivots[c];
    }
    const double rel = std::abs(result.mean[k] / (m1 / m0) - 1.0);
    worst = std::max(worst, rel);
    INFO("W = " << result.work[k] << ": synthetic mean AR " << m1 / m0 << ", PBM " << result.mean[k] << "; particles "
                << m0 << " vs " << result.M0[k]);
    CHECK(rel < 0.01);
    CHECK(result.M0[k] / m0 == Approx(1.0).epsilon(0.02));
  }
  WARN("round trip: largest relative difference in mean AR " << worst);
}
