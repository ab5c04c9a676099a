// needle-bench-pbm: what PBM accuracy costs in time. Sweeps the number of classes and the
// relative tolerance and prints wall time and error against two oracles:
//   (a) paper-extended (shipped kernels and run file, 0-750 s) against the exact solution of
//       the same discrete system (Reid's formula in τ = ∫k dt): the time-integration error;
//   (b) Ziff–McGrady exponential start (S = x, b = 2/y) against the analytic solution: the
//       discretisation and time-integration error together.
// Optionally writes the discrete systems and exact solutions to HDF5 for the SciPy peer
// (bench/pbm/scipy_peer.py), which solves the same systems with solve_ivp(BDF).
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <numeric>

#include "common/hdf5/H5File.hpp"
#include "common/log/Log.hpp"
#include "oracles/ReidSolution.hpp"
#include "oracles/ZiffMcGrady.hpp"
#include "pbm/run/PbmRun.hpp"

using namespace needle;
using namespace needle::pbm;

namespace {

using Clock = std::chrono::steady_clock;

struct Timed {
  Trajectory trajectory;
  double median_s = 0;
};

// Median wall time of repeated solves, repeating for at least `min_seconds` (and 3 times).
Timed timeSolve(const BreakageModel& m, const std::vector<double>& N0, const std::vector<double>& times,
                const SolverOptions& o, double min_seconds) {
  std::vector<double> walls;
  Timed out;
  const auto start = Clock::now();
  while (walls.size() < 3 || std::chrono::duration<double>(Clock::now() - start).count() < min_seconds) {
    const auto t0 = Clock::now();
    out.trajectory = integrate(m, N0, times, o);
    walls.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    if (walls.size() >= 200) break;
  }
  std::sort(walls.begin(), walls.end());
  out.median_s = walls[walls.size() / 2];
  return out;
}

// The arithmetic no BDF integrator of this system can avoid: one right-hand side per RHS
// evaluation and one triangular back-substitution (the same n²/2 multiply-adds) per Newton
// iteration. Timed as repeated RHS evaluations; what CVODE adds is the rest of the wall time.
double arithmeticFloorSeconds(const BreakageModel& m, const std::vector<double>& N0, const SolverStats& s) {
  std::vector<double> dNdt(N0.size());
  long calls = 0;
  const auto t0 = Clock::now();
  double elapsed = 0;
  while (calls < 1000 || elapsed < 0.05) {
    m.rhs(1.0 + 1e-9 * static_cast<double>(calls), N0.data(), dNdt.data());
    ++calls;
    elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
  }
  return elapsed / static_cast<double>(calls) * static_cast<double>(s.rhs_evals + s.nonlinear_iters);
}

std::vector<double> splitNumbers(const std::string& s) {
  std::vector<double> v;
  std::size_t pos = 0;
  while (pos < s.size()) {
    const std::size_t next = s.find(',', pos);
    v.push_back(std::stod(s.substr(pos, next - pos)));
    if (next == std::string::npos) break;
    pos = next + 1;
  }
  return v;
}

// The paper-extended run on n classes, and its autonomous twin (p = 0, dW/dt = 1) whose
// exact solution at τ(t) = W(t)^{p+1}/(p+1) is the time-dependent run's exact solution.
struct PaperCase {
  RunConfig run;
  BreakageModel model;
  BreakageModel autonomous;
  double p;
};

PaperCase paperCase(const std::string& source, std::size_t n) {
  auto kernels_json = JsonInput::parseFile(source + "/data/kernels/paper-2019.json");
  auto run_json = JsonInput::parseFile(source + "/data/pbm/paper-extended.json");
  run_json["grid"]["classes"] = n;
  run_json["output"]["times"] = {0, 150, 375, 750};
  RunConfig run = RunConfig::fromJson(run_json, "paper-extended.json (" + std::to_string(n) + " classes)", source + "/data/pbm");
  const KernelsFile kernels = KernelsFile::fromJson(kernels_json, "paper-2019.json");
  const double p = kernels_json["rate"]["p"].get<double>();
  auto auto_json = kernels_json;
  auto_json["rate"]["p"] = 0.0;
  const KernelsFile auto_kernels = KernelsFile::fromJson(auto_json, "paper-2019.json (p = 0)");
  BreakageModel model = buildModel(run, kernels);
  BreakageModel autonomous(run.grid, buildKernels(auto_kernels, run.grid, run.below_grid), WorkRate{1.0, 1.0});
  return {std::move(run), std::move(model), std::move(autonomous), p};
}

std::vector<double> rowMajorSystem(const BreakageModel& m) {
  const std::size_t n = m.size();
  std::vector<double> S(n), A(n * n, 0.0);
  m.rates(0.0, S);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i; j < n; ++j) A[i * n + j] = m.jacobian(i, j, S);
  return A;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"needle-bench-pbm: PBM wall time and error against oracles, over classes and rtol"};
  std::string source = NEEDLE_SOURCE_DIR, classes = "25,50,100,200,400,1000", rtols = "1e-4,1e-5,1e-6,1e-8,1e-10";
  std::string peer_h5, csv_path, solvers = "triangular";
  double min_seconds = 0.3, atol_rel = -1;
  bool skip_ziff = false;
  app.add_option("--source", source, "needlebreak source folder (for data/)")->capture_default_str();
  app.add_option("--classes", classes, "comma-separated numbers of classes")->capture_default_str();
  app.add_option("--rtols", rtols, "comma-separated relative tolerances")->capture_default_str();
  app.add_option("--solvers", solvers, "comma-separated linear solvers: triangular, dense, klu")->capture_default_str();
  app.add_option("--min-seconds", min_seconds, "repeat each solve for at least this long (median reported)")->capture_default_str();
  app.add_option("--atol-rel", atol_rel, "absolute tolerance as a fraction of the initial total number (default: the solver's)");
  app.add_flag("--skip-ziff-mcgrady", skip_ziff, "only part (a)");
  app.add_option("--csv", csv_path, "also write part (a) as CSV here");
  app.add_option("--peer-h5", peer_h5, "write the paper systems and exact solutions here for bench/pbm/scipy_peer.py");
  CLI11_PARSE(app, argc, argv);
  setupLogging("needle-bench-pbm", -1);  // warnings only, on stderr
  const auto ns = splitNumbers(classes), tols = splitNumbers(rtols);
  std::vector<std::string> solver_list;
  for (std::size_t pos = 0; pos <= solvers.size();) {
    const std::size_t next = std::min(solvers.find(',', pos), solvers.size());
    solver_list.push_back(solvers.substr(pos, next - pos));
    pos = next + 1;
  }

  FILE* csv = csv_path.empty() ? nullptr : std::fopen(csv_path.c_str(), "w");
  if (!csv_path.empty() && !csv) {
    std::fprintf(stderr, "cannot write %s\n", csv_path.c_str());
    return 1;
  }
  if (csv) std::fprintf(csv, "classes,solver,rtol,wall_s,steps,rhs_evals,max_error_over_total,length_drift,min_N_over_total,floor_s\n");
  std::unique_ptr<h5::Writer> peer;
  if (!peer_h5.empty()) peer = std::make_unique<h5::Writer>(peer_h5);

  std::printf("## (a) paper-extended, 0-750 s, outputs at 150/375/750 s: error against the exact discrete solution\n\n");
  std::printf("RHS + Newton ms: the time of the right-hand sides and back-substitutions alone (a floor for\n"
              "any BDF solve with these step and iteration counts; the rest of the wall time is CVODE's).\n\n");
  std::printf("| classes | solver | rtol | wall ms (median) | RHS + Newton ms | steps | RHS evals | max error / total N | length drift | min N / total |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (double nd : ns) {
    const auto n = static_cast<std::size_t>(nd);
    const PaperCase pc = paperCase(source, n);
    const auto& N0 = pc.run.initial.N;
    const double total0 = std::accumulate(N0.begin(), N0.end(), 0.0);
    const double L0 = [&] { double s = 0; for (std::size_t i = 0; i < n; ++i) s += N0[i] * pc.run.grid.pivots[i]; return s; }();
    const oracles::ReidSolution exact(rowMajorSystem(pc.autonomous), N0);
    std::vector<std::vector<double>> exact_at;
    for (double t : pc.run.times) exact_at.push_back(exact.at(std::pow(pc.model.work(t), pc.p + 1) / (pc.p + 1)));
    if (peer) {
      auto g = peer->group("n" + std::to_string(n));
      const auto A = rowMajorSystem(pc.autonomous);
      std::vector<double> s(n);
      pc.autonomous.rates(0.0, s);
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> net = pc.model.net();
      g.matrix("net", std::span<const double>(net.data(), n * n), n, n, "1", "b_ij - delta_ij");
      g.column("s", s, "1", "S_i per unit tau; S_i(t) = s_i * dWdt * W(t)^p");
      g.column("N0", N0, "1");
      g.column("times", pc.run.times, "s");
      std::vector<double> flat;
      for (const auto& row : exact_at) flat.insert(flat.end(), row.begin(), row.end());
      g.matrix("exact", flat, exact_at.size(), n, "1", "exact discrete solution at the times");
      g.attribute("dWdt", pc.model.workRate().dWdt());
      g.attribute("p", pc.p);
      g.attribute("total", total0);
    }
    for (const auto& solver : solver_list)
      for (double rtol : tols) {
        SolverOptions o = pc.run.solver;
        o.rtol = rtol;
        o.linear_solver = solver;
        if (atol_rel > 0) o.atol = atol_rel * total0;
        const Timed r = timeSolve(pc.model, N0, pc.run.times, o, min_seconds);
        double err = 0, drift = 0, min_n = 0;
        for (std::size_t k = 0; k < pc.run.times.size(); ++k) {
          double L = 0;
          for (std::size_t i = 0; i < n; ++i) {
            const double v = r.trajectory.N(k, i);
            err = std::max(err, std::abs(v - exact_at[k][i]));
            L += v * pc.run.grid.pivots[i];
            min_n = std::min(min_n, v);
          }
          drift = std::max(drift, std::abs(L - L0) / L0);
        }
        const double floor_s = arithmeticFloorSeconds(pc.model, N0, r.trajectory.stats);
        std::printf("| %zu | %s | %.0e | %.3f | %.3f | %ld | %ld | %.2e | %.1e | %.1e |\n", n, solver.c_str(), rtol,
                    1e3 * r.median_s, 1e3 * floor_s, r.trajectory.stats.steps, r.trajectory.stats.rhs_evals,
                    err / total0, drift, min_n / total0);
        std::fflush(stdout);
        if (csv)
          std::fprintf(csv, "%zu,%s,%.1e,%.6e,%ld,%ld,%.3e,%.2e,%.2e,%.6e\n", n, solver.c_str(), rtol, r.median_s,
                       r.trajectory.stats.steps, r.trajectory.stats.rhs_evals, err / total0, drift, min_n / total0,
                       floor_s);
      }
  }

  if (skip_ziff) {
    if (peer) peer->commit();
    if (csv) std::fclose(csv);
    return 0;
  }
  std::printf("\n## (b) Ziff-McGrady exponential start on [0, 30], t = 1 and 3: error against the analytic solution\n\n");
  std::printf("| classes | rtol | wall ms (median) | steps | L1 error of class numbers / M0 |\n|---|---|---|---|---|\n");
  const oracles::ZiffMcGradyExponential zm;
  const nlohmann::json zk = {{"schema", kKernelsSchema}, {"size_variable", "length"},
                             {"rate", {{"form", "power_law_size"}, {"per", "time"}, {"k", 1.0}, {"lambda", 1.0}}},
                             {"daughters", {{"form", "uniform_binary"}}}};
  for (double nd : ns) {
    const auto n = static_cast<std::size_t>(nd);
    const SizeGrid g = SizeGrid::uniform(SizeVariable::Length, 0.0, 30.0, n);
    const BreakageModel m(g, buildKernels(KernelsFile::fromJson(zk, "ziff-mcgrady"), g, BelowGrid::KeepCount), WorkRate{});
    std::vector<double> N0(n);
    for (std::size_t i = 0; i < n; ++i) N0[i] = zm.numberIn(g.edges[i], g.edges[i + 1], 0.0);
    const std::vector<double> times{0.0, 1.0, 3.0};
    for (double rtol : tols) {
      SolverOptions o;
      o.rtol = rtol;
      if (atol_rel > 0) o.atol = atol_rel;  // M0(0) = 1
      const Timed r = timeSolve(m, N0, times, o, min_seconds);
      double err = 0;
      for (std::size_t k = 1; k < times.size(); ++k) {
        double e = 0;
        for (std::size_t i = 0; i < n; ++i) e += std::abs(r.trajectory.N(k, i) - zm.numberIn(g.edges[i], g.edges[i + 1], times[k]));
        err = std::max(err, e / zm.moment(0, times[k]));
      }
      std::printf("| %zu | %.0e | %.3f | %ld | %.2e |\n", n, rtol, 1e3 * r.median_s, r.trajectory.stats.steps, err);
      std::fflush(stdout);
    }
  }
  if (peer) peer->commit();
  if (csv) std::fclose(csv);
  return 0;
}
