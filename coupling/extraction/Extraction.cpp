// See Extraction.hpp.
#include "coupling/extraction/Extraction.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>

#include "common/errors/InputError.hpp"
#include "common/hdf5/H5File.hpp"
#include "common/io/AtomicOutput.hpp"
#include "pbm/kernels/Kernels.hpp"

namespace needle::coupling {

namespace {

nlohmann::json rateJson(const RateFit& f, double reference_c) {
  nlohmann::json fit = {{"method", "Poisson maximum likelihood on (interval, class) event counts with exact exposures, GSL BFGS"},
                        {"covariance_A_p_c", f.covariance},
                        {"events", f.events},
                        {"cells", f.cells},
                        {"classes_with_events", f.classes_with_events},
                        {"pearson_chi2", f.pearson_chi2},
                        {"deviance", f.deviance},
                        {"dof", f.dof},
                        {"dispersion", f.dispersion},
                        {"p_value", f.p_value},
                        {"converged", f.converged},
                        {"c_fixed", f.c_fixed},
                        {"flags", f.flags}};
  if (f.c_fixed) fit["c_fixed_at"] = reference_c;
  nlohmann::json se = {{"A", f.A_se}, {"p", f.p_se}};
  if (!f.c_fixed) se["c"] = f.c_se;
  // The covariance of the fitted parameters alone (a fixed c has none): what a prediction band draws from.
  const std::size_t k = f.c_fixed ? 2 : 3;
  std::vector<std::vector<double>> cov(k, std::vector<double>(k));
  for (std::size_t i = 0; i < k; ++i)
    for (std::size_t j = 0; j < k; ++j) cov[i][j] = f.covariance.at(i).at(j);
  const std::vector<std::string> names = f.c_fixed ? std::vector<std::string>{"A", "p"} : std::vector<std::string>{"A", "p", "c"};
  return {{"form", "work_power_exp"}, {"A", f.A},           {"p", f.p},
          {"c", f.c},                 {"standard_errors", se}, {"covariance", {{"parameters", names}, {"matrix", cov}}},
          {"fit", fit}};
}

// Runs a fit; its refusal ("too few events") is prefixed with the DEM file it came from.
template <class Fit>
void namingFile(const std::filesystem::path& file, Fit&& fit) {
  try {
    fit();
  } catch (const InputError& e) {
    throw InputError(file.string() + ": " + e.what());
  }
}

// The paper's method as a fit record, and as a rate block when it is the kernel's rate.
nlohmann::json paperFitJson(const PaperRateFit& f, const PaperFitOptions& o) {
  return {{"method", "paper Eq. 12 per (interval, class) from the histogram counts, classes AR " + std::to_string(o.min_ar) +
                         "-" + std::to_string(o.max_ar) + "; c from ln S = ln A + p ln W + c AR (least squares over S > 0); "
                         "A, p from S exp(-c AR) = A W^p (GSL nonlinear least squares, every cell)"},
          {"reading", paperReadingName(f.reading)},
          {"A", f.A}, {"p", f.p}, {"c", f.c}, {"A_se", f.A_se}, {"p_se", f.p_se}, {"c_se", f.c_se}, {"c_fixed", f.c_fixed},
          {"collapse", {{"A", std::exp(f.log_A)}, {"p", f.log_p}, {"c", f.c}, {"ln_A_se", f.log_A_se}, {"p_se", f.log_p_se}}},
          {"cells", f.cells.size()}, {"positive_cells", f.positive_cells}, {"rms_residual", f.rms},
          {"converged", f.converged}, {"flags", f.flags}};
}

nlohmann::json paperRateJson(const PaperRateFit& f, const PaperFitOptions& o) {
  // c comes from the collapse and A, p from the power fit: their cross-covariances are not estimated.
  const double cc = f.c_fixed ? 0.0 : f.c_se * f.c_se;
  return {{"form", "work_power_exp"}, {"A", f.A}, {"p", f.p}, {"c", f.c},
          {"standard_errors", {{"A", f.A_se}, {"p", f.p_se}, {"c", f.c_se}}},
          {"covariance", {{"parameters", {"A", "p", "c"}},
                          {"matrix", {{f.A_se * f.A_se, 0.0, 0.0}, {0.0, f.p_se * f.p_se, 0.0}, {0.0, 0.0, cc}}}}},
          {"fit", paperFitJson(f, o)}};
}

nlohmann::json gaussianFitJson(const GaussianFit& g, const std::string& method) {
  return {{"method", method}, {"mean", g.mean}, {"sd", g.sd}, {"mean_se", g.mean_se}, {"sd_se", g.sd_se},
          {"cov_mean_sd", g.cov}, {"events", g.events}, {"log_likelihood", g.log_likelihood}, {"chi2", g.chi2},
          {"dof", g.dof}, {"converged", g.converged}, {"flags", g.flags}};
}

}  // namespace

std::vector<std::string> fitFailures(const RateFit& r, const GaussianFit* d) {
  std::vector<std::string> why;
  auto bad = [](double se) { return !std::isfinite(se) || !(se > 0); };
  if (!r.converged) why.push_back("the rate fit did not converge");
  if (!r.identifiable || bad(r.A_se) || bad(r.p_se) || (!r.c_fixed && bad(r.c_se)))
    why.push_back("the rate fit's covariance is singular (A, p" + std::string(r.c_fixed ? "" : ", c") +
                  " not all identifiable: standard errors " + std::to_string(r.A_se) + ", " + std::to_string(r.p_se) +
                  (r.c_fixed ? "" : ", " + std::to_string(r.c_se)) + ")");
  if (d && !d->converged) why.push_back("the daughter fit did not converge");
  if (d && (!d->identifiable || bad(d->mean_se) || bad(d->sd_se)))
    why.push_back("the daughter fit's covariance is singular (standard errors " + std::to_string(d->mean_se) + ", " +
                  std::to_string(d->sd_se) + ")");
  return why;
}

Extraction extract(const DemBreakageLog& log, const ExtractionOptions& o, const Provenance& provenance) {
  if (std::none_of(log.hist_work.begin(), log.hist_work.end(), [](double w) { return w > 0; }))
    throw InputError(log.path.string() + ": /histograms/work: W stays 0 throughout (the scene turns no impeller under a lid "
                     "stress), so rates per unit work (paper Eq. 12) cannot be fitted");
  Extraction x;
  const OccupancyOptions oo{o.work_min, o.work_max, o.outputs_per_interval};
  x.fine = reconstructOccupancy(log, analysisGrid(log, {}), oo);
  x.tables = reconstructOccupancy(log, analysisGrid(log, o.class_edges), oo);
  if (x.fine.intervals() == 0)
    throw InputError(log.path.string() + ": no output interval lies inside the work window [" + std::to_string(o.work_min) +
                     ", " + std::to_string(o.work_max) + "] (W counted from the start of breakage)");
  RateFitOptions ro;
  ro.min_parent = 2.0 * o.min_fragment_ar;
  ro.min_events = o.min_events;
  ro.allow_sparse = o.allow_sparse;
  RateFitOptions fixed = ro;
  fixed.fixed_c = o.fixed_c.value_or(o.reference_c);
  namingFile(log.path, [&] {
    x.rate_fixed_c = fitWorkPowerExp(x.fine, fixed);
    if (!o.fixed_c) x.rate = fitWorkPowerExp(x.fine, ro);
  });
  const RateFit& primary = o.fixed_c ? x.rate_fixed_c : x.rate;
  const bool paper_rate = o.rate_method == "paper";
  if (!paper_rate && o.rate_method != "ml") throw InputError("--rate-method: '" + o.rate_method + "' is not ml or paper");
  const PaperFitOptions po{o.paper_reading, o.class_edges, o.paper_min_ar, o.paper_max_ar, o.outputs_per_interval, o.work_min, o.work_max, o.fixed_c};
  try {
    x.paper = fitPaperEq12(log, po);
  } catch (const InputError& e) {
    if (paper_rate) throw;
    x.paper_error = e.what();
  }

  namingFile(log.path, [&] {
    x.daughters_mle = fitTruncatedGaussian(x.fine.fractions, x.fine.fraction_parent_ar, o.min_fragment_ar, o.min_events, o.allow_sparse);
  });
  x.fractions = fractionHistogram(x.fine.fractions, o.fraction_bins);
  x.daughters_histogram = fitGaussianToHistogram(x.fractions);

  nlohmann::json daughters;
  if (o.daughters_form == "fraction_table") {
    std::vector<double> density(x.fractions.counts.size());
    for (std::size_t k = 0; k < density.size(); ++k)
      density[k] = x.fractions.counts[k] / (x.fractions.edges[k + 1] - x.fractions.edges[k]);
    daughters = {{"form", "fraction_table"}, {"edges", x.fractions.edges}, {"density", density},
                 {"counts", x.fractions.counts}, {"min_fragment", o.min_fragment_ar}};
  } else {
    daughters = {{"form", "gaussian"},
                 {"mean", x.daughters_mle.mean},
                 {"sd", x.daughters_mle.sd},
                 {"min_fragment", o.min_fragment_ar},
                 {"standard_errors", {{"mean", x.daughters_mle.mean_se}, {"sd", x.daughters_mle.sd_se}}},
                 {"covariance",
                  {{"parameters", {"mean", "sd"}},
                   {"matrix", {{x.daughters_mle.mean_se * x.daughters_mle.mean_se, x.daughters_mle.cov},
                               {x.daughters_mle.cov, x.daughters_mle.sd_se * x.daughters_mle.sd_se}}}}}};
  }
  daughters["fit"] = {
      {"maximum_likelihood", gaussianFitJson(x.daughters_mle, "truncated normal, one daughter per event, bounds [1/AR, 1-1/AR]")},
      {"histogram", gaussianFitJson(x.daughters_histogram, "least squares against the fraction histogram of both daughters, weights 1/count")}};
  auto failures = fitFailures(primary, o.daughters_form == "gaussian" ? &x.daughters_mle : nullptr);
  if (paper_rate) {  // the likelihood fit is then only the alternative: its failures do not count
    failures.erase(std::remove_if(failures.begin(), failures.end(), [](const std::string& f) { return f.rfind("the rate fit", 0) == 0; }),
                   failures.end());
    if (!x.paper->converged) failures.push_back("the paper method's power-law fit did not converge");
  }
  if (!failures.empty() && !o.accept_unconverged) {
    std::string why;
    for (const auto& f : failures) why += (why.empty() ? "" : "; ") + f;
    throw InputError(log.path.string() + ": " + why + " (more events, a wider --work-min/--work-max window, or "
                     "another --fix-c; --accept-unconverged writes it anyway, flagged)");
  }
  if (!failures.empty()) daughters["fit"]["accepted_unconverged"] = failures;
  nlohmann::json rate = paper_rate ? paperRateJson(*x.paper, po) : rateJson(primary, fixed.fixed_c.value());
  if (!failures.empty()) rate["fit"]["accepted_unconverged"] = failures;
  if (paper_rate) {
    rate["fit"]["alternative"] = rateJson(primary, fixed.fixed_c.value());
  } else {
    rate["fit"]["alternative"] = o.fixed_c ? nlohmann::json(nullptr) : rateJson(x.rate_fixed_c, fixed.fixed_c.value());
    rate["fit"]["paper_method"] = x.paper ? paperFitJson(*x.paper, po) : nlohmann::json{{"not_computed", x.paper_error}};
  }
  x.kernels = {{"schema", pbm::kKernelsSchema},
               {"description", "Extracted by needle-extract from " + log.path.string()},
               {"size_variable", "aspect_ratio"},
               {"work", {{"definition", "W = omega t sigma_lid/sigma_Y, counted from the start of breakage"}, {"omega_unit", "rad/s"}}},
               {"rate", rate},
               {"daughters", daughters},
               {"provenance", provenance.toJson()}};
  // The kernels must be what needle-pbm reads: parse them back with its own loader.
  pbm::KernelsFile::fromJson(x.kernels, "extracted kernels");
  return x;
}

void writeKernelsJson(const std::filesystem::path& path, const nlohmann::json& kernels) {
  writeAtomically(path, [&](std::ostream& f) { f << kernels.dump(2) << "\n"; });
}

void writeSidecar(const std::filesystem::path& path, const Extraction& x, const Provenance& provenance) {
  h5::Writer w(path);
  const Occupancy& t = x.tables;
  const std::size_t M = t.intervals(), C = t.classes();
  auto classes = w.group("classes");
  classes.column("edges", t.grid.edges, "1", "aspect-ratio class edges");
  classes.column("pivot", t.grid.pivots, "1", "class centres");
  auto iv = w.group("intervals");
  iv.column("work_start", t.W_start, "1", "W counted from the start of breakage");
  iv.column("work_end", t.W_end, "1");
  iv.column("time_start", t.t_start, "s");
  iv.column("time_end", t.t_end, "s");
  iv.column("mean_ar", t.mean_ar, "1", "system number-mean AR at the start of the interval (paper Fig. 19)");
  std::vector<double> S_t(M * C), S_t_se(M * C), S_w(M * C), S_w_se(M * C), scaled(M * C), scaled_se(M * C);
  const double c = x.kernels["rate"]["c"].get<double>();
  for (std::size_t i = 0; i < M * C; ++i) {
    const double k = t.events[i], et = t.exposure_t[i], ew = t.exposure_W[i], f = std::exp(-c * t.grid.pivots[i % C]);
    S_t[i] = et > 0 ? k / et : NAN;
    S_t_se[i] = et > 0 ? std::sqrt(k) / et : NAN;
    S_w[i] = ew > 0 ? k / ew : NAN;
    S_w_se[i] = ew > 0 ? std::sqrt(k) / ew : NAN;
    scaled[i] = S_w[i] * f;
    scaled_se[i] = S_w_se[i] * f;
  }
  auto rates = w.group("rates");
  rates.attribute("note", std::string("NaN where a class held no particles in the interval (no exposure)"));
  rates.matrix("events", t.events, M, C, "1", "breakage events per interval and parent class");
  rates.matrix("exposure_time", t.exposure_t, M, C, "s", "integral of N_i dt (exact, from the event log)");
  rates.matrix("exposure_work", t.exposure_W, M, C, "1", "integral of N_i dW");
  rates.matrix("S_time", S_t, M, C, "1/s", "paper Eq. 6");
  rates.matrix("S_time_se", S_t_se, M, C, "1/s", "Poisson: sqrt(events)/exposure");
  rates.matrix("S_work", S_w, M, C, "1", "paper Eq. 12: per unit dimensionless work");
  rates.matrix("S_work_se", S_w_se, M, C, "1");
  rates.matrix("S_scaled", scaled, M, C, "1", "S_work exp(-c AR) with the kernel's c (paper Fig. 18b)");
  rates.matrix("S_scaled_se", scaled_se, M, C, "1");
  std::vector<double> b(C * C, 0.0);
  for (std::size_t j = 0; j < C; ++j) {
    double col = 0;
    for (std::size_t i = 0; i < C; ++i) col += t.daughters[i * C + j];
    for (std::size_t i = 0; i < C; ++i) b[i * C + j] = col > 0 ? 2.0 * t.daughters[i * C + j] / col : 0.0;
  }
  auto d = w.group("daughters");
  d.matrix("D", t.daughters, C, C, "1", "daughters in class i (row) from parents in class j (column), paper Eq. 7");
  d.matrix("b", b, C, C, "1", "D normalised so that each parent column sums to 2");
  auto fr = w.group("fractions");
  fr.column("edges", x.fractions.edges, "1", "daughter/parent length fraction");
  fr.column("counts", x.fractions.counts, "1", "both daughters of every event");
  if (x.paper) {
    const auto& cells = x.paper->cells;
    std::vector<double> W(cells.size()), ar(cells.size()), S(cells.size()), dN(cells.size()), N(cells.size());
    for (std::size_t i = 0; i < cells.size(); ++i) {
      W[i] = cells[i].W;
      ar[i] = cells[i].ar;
      S[i] = cells[i].S;
      dN[i] = cells[i].dN;
      N[i] = cells[i].N;
    }
    auto pm = w.group("paper_method");
    pm.attribute("reading", paperReadingName(x.paper->reading));
    pm.column("work", W, "1", "W where the reading places S (interval midpoint; the interval's end for cumulative)");
    pm.column("parent_ar", ar, "1", "class centre");
    pm.column("S", S, "1", "paper Eq. 12: dN / (N dW)");
    pm.column("dN", dN, "1", "Eq. 12's numerator under the reading");
    pm.column("N", N, "1", "the class count it divides by");
  }
  auto checks = w.group("checks");
  checks.attribute("events_used", static_cast<long long>(t.events_used));
  checks.attribute("events_with_parent_outside_classes", static_cast<long long>(t.events_outside_grid));
  checks.attribute("max_occupancy_mismatch", x.fine.max_mismatch);
  w.group("kernels").text("json", x.kernels.dump(2));
  provenance.write(w.group("provenance"));
  w.commit();
}

}  // namespace needle::coupling
