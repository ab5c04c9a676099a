// The paper's own extraction (coupling/paperfit: Eq. 12, Fig. 18's collapse and power fit) on
// synthetic breakage with known kernels (tests/synthetic): read as breaks per interval it
// recovers the kernel where class counts barely change, and is biased where classes fill with
// daughters; read as breaks since breakage began it turns a rate A W^p into the curve
// A W^(p+1) / ((p+1) ΔW), whatever the sign of p: the analytic oracle for a steady class.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <filesystem>

#include "coupling/extraction/Extraction.hpp"
#include "coupling/paperfit/PaperRateFit.hpp"
#include "synthetic/SyntheticBreakage.hpp"

namespace fs = std::filesystem;
using namespace needle;
using namespace needle::coupling;

namespace {

fs::path demFile(const std::string& name, const synthetic::Experiment& e, const synthetic::Kernel& k) {
  const fs::path p = fs::temp_directory_path() / "needle-paper-method-tests" / (name + ".h5");
  fs::create_directories(p.parent_path());
  fs::remove(p);
  synthetic::writeDemH5(p, e, k);
  return p;
}

// Integer AR classes as the paper's figures use, outputs every `dt` seconds.
synthetic::Experiment experiment(std::size_t particles, double ar_mean, double ar_sd, double dt, int outputs,
                                 unsigned long seed) {
  synthetic::Experiment e;
  e.particles = particles;
  e.ar_mean = ar_mean;
  e.ar_sd = ar_sd;
  e.seed = seed;
  e.edges = synthetic::uniformEdges(0.5, 30.5, 30);
  for (int k = 0; k <= outputs; ++k) e.output_times.push_back(dt * k);
  return e;
}

}  // namespace

// Few breaks (the classes keep their counts to a few per cent) and a falling rate, as needle-dem's
// beds give. The first two intervals are left out: there a rate W^p with p < 0 changes so fast
// that its value at the midpoint is not its mean over the interval.
TEST_CASE("the paper method: per interval it recovers the kernel; cumulatively W^p becomes W^(p+1)", "[coupling][oracle][paper]") {
  synthetic::Kernel truth;
  truth.A = 2e-4;
  truth.p = -0.45;
  truth.c = 0.45;
  const double dt = 25.0;
  const synthetic::Experiment e = experiment(200000, 8, 1.5, dt, 30, 7);
  const fs::path dem = demFile("cumulative", e, truth);
  const DemBreakageLog log = DemBreakageLog::read(dem);
  const double dW = e.dWdt * dt;
  PaperFitOptions interval, cumulative;
  interval.work_min = cumulative.work_min = 2 * dW * (1 - 1e-9);
  cumulative.reading = PaperReading::cumulative;
  const PaperRateFit fi = fitPaperEq12(log, interval), fc = fitPaperEq12(log, cumulative);
  const double A_cum = truth.A / ((truth.p + 1) * dW);
  INFO("interval: A " << fi.A << " +- " << fi.A_se << ", p " << fi.p << " +- " << fi.p_se << ", c " << fi.c << " +- "
                      << fi.c_se << "; cumulative: A " << fc.A << " (oracle " << A_cum << ") p " << fc.p << " +- " << fc.p_se
                      << ", c " << fc.c << " +- " << fc.c_se << "; events " << log.events.size());
  REQUIRE(fi.converged);
  REQUIRE(fc.converged);
  CHECK(fi.cells.size() == 5 * 28);  // classes 6..10, every interval populated
  // A and c are strongly correlated (AR 6-10 lies far from 0): compare the rate at the range's
  // centre, AR 8, whose error given c is A's.
  auto at8 = [](double A, double c) { return A * std::exp(8 * c); };
  CHECK(std::abs(at8(fi.A, fi.c) - at8(truth.A, truth.c)) < 3 * at8(fi.A_se, fi.c));
  CHECK(std::abs(fi.p - truth.p) < 3 * fi.p_se);
  CHECK(std::abs(fi.c - truth.c) < 3 * fi.c_se);
  CHECK(fc.p > 0);  // the sign flips
  // The oracle A W^(p+1) / ((p+1) ΔW) holds for constant class counts; here they drift by a few
  // per cent over the run, which moves the exponent by about that fraction of one.
  CHECK(fc.p == Approx(truth.p + 1).margin(0.05));
  CHECK(fc.c == Approx(truth.c).margin(0.05));
  CHECK(at8(fc.A, fc.c) == Approx(at8(A_cum, truth.c)).epsilon(0.1));

  SECTION("and needle-extract writes it beside the likelihood fit, or as the kernel's rate") {
    const char* argv[] = {"test"};
    ExtractionOptions o;
    o.paper_reading = PaperReading::cumulative;
    const Extraction x = extract(log, o, Provenance("test", 1, argv));
    const auto& rec = x.kernels["rate"]["fit"]["paper_method"];
    CHECK(rec["reading"] == "cumulative");
    CHECK(x.kernels["rate"]["p"].get<double>() == Approx(x.rate.p));  // the likelihood fit stays the kernel's rate
    o.rate_method = "paper";
    const Extraction y = extract(log, o, Provenance("test", 1, argv));
    CHECK(y.kernels["rate"]["p"].get<double>() == Approx(rec["p"].get<double>()));
    CHECK(y.kernels["rate"]["fit"]["alternative"]["p"].get<double>() == Approx(x.rate.p));
  }
}

// Section 5.5's bed: a Gaussian AR 12/2, so classes 6-10 fill with daughters during each
// interval, and Eq. 12 divides by the count at the interval's start. The likelihood fit, which
// integrates the exact occupancy, is the control: it recovers the kernel on the same file.
TEST_CASE("the paper method per interval is biased where classes fill with daughters; the likelihood fit is not",
          "[coupling][oracle][paper]") {
  const synthetic::Kernel truth;  // A 0.055, p 0.5, c 0.5: the paper's kernel
  synthetic::Experiment e = experiment(40000, 12, 2, 25.0, 30, 5);  // W to 1.55
  e.edges = synthetic::uniformEdges(0.5, 30.5, 300);  // fine classes for the likelihood fit, merged for the paper's
  const DemBreakageLog log = DemBreakageLog::read(demFile("filling", e, truth));
  const char* argv[] = {"test"};
  ExtractionOptions o;
  o.class_edges = synthetic::uniformEdges(0.5, 30.5, 30);
  const Extraction x = extract(log, o, Provenance("test", 1, argv));
  const PaperRateFit& f = *x.paper;
  INFO("likelihood: p " << x.rate.p << " +- " << x.rate.p_se << ", c " << x.rate.c << " +- " << x.rate.c_se
                        << "; paper method: A " << f.A << ", p " << f.p << " +- " << f.p_se << ", c " << f.c << " +- " << f.c_se);
  CHECK(std::abs(x.rate.p - truth.p) < 3 * x.rate.p_se);
  CHECK(std::abs(x.rate.c - truth.c) < 3 * x.rate.c_se);
  CHECK(truth.p - f.p > 3 * f.p_se);  // the paper method's exponent comes out low
}

// Read as net loss, classes 6-10 of a Gaussian AR 12/2 bed gain daughters faster than they lose
// parents, so most cells' S is negative and the rest scatter about zero. Least squares then runs
// A W^p towards the zero curve (A to 0, or p in the hundreds where every W < 1): that must be flagged as no
// fit, not written as an exponent.
TEST_CASE("the paper method flags a power fit that degenerates to the zero curve", "[coupling][paper]") {
  synthetic::Kernel truth;
  truth.A = 0.02;
  truth.p = -0.5;
  truth.c = 0.3;
  synthetic::Experiment e = experiment(40000, 12, 2, 2.0, 30, 11);
  const DemBreakageLog log = DemBreakageLog::read(demFile("net", e, truth));
  PaperFitOptions net, interval;
  net.reading = PaperReading::net;
  const PaperRateFit fn = fitPaperEq12(log, net), fi = fitPaperEq12(log, interval);
  INFO("net: A " << std::setprecision(17) << fn.A << ", p " << fn.p << ", " << fn.positive_cells << " of " << fn.cells.size()
                 << " cells S > 0; interval: p " << fi.p << " +- " << fi.p_se);
  CHECK_FALSE(fn.converged);
  CHECK(std::any_of(fn.flags.begin(), fn.flags.end(),
                  [](const std::string& s) { return s.find("degenerates") != std::string::npos; }));
  CHECK(fi.converged);  // the same file read per interval fits
}

TEST_CASE("the paper method refuses a range without classes, naming the file", "[coupling][paper]") {
  const synthetic::Experiment e = experiment(2000, 12, 2, 25.0, 4, 3);
  const fs::path dem = demFile("refuse", e, synthetic::Kernel{});
  const DemBreakageLog log = DemBreakageLog::read(dem);
  PaperFitOptions o;
  o.min_ar = 40;
  o.max_ar = 50;
  CHECK_THROWS_WITH(fitPaperEq12(log, o), Catch::Contains(dem.string()) && Catch::Contains("--paper-classes"));
  CHECK_THROWS_WITH(parsePaperReading("total"), Catch::Contains("interval, net, cumulative"));
}
