// See SyntheticBreakage.hpp.
#include "synthetic/SyntheticBreakage.hpp"

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>

#include "common/hdf5/H5File.hpp"
#include "common/provenance/Sha256.hpp"

namespace needle::synthetic {

namespace {

// Sums of particle weights with O(log n) update and selection (a Fenwick tree).
class WeightTree {
 public:
  explicit WeightTree(std::size_t n) : tree_(n + 1, 0.0), value_(n, 0.0) {}
  std::size_t capacity() const { return value_.size(); }
  void set(std::size_t i, double w) {
    const double d = w - value_[i];
    value_[i] = w;
    for (std::size_t k = i + 1; k < tree_.size(); k += k & (~k + 1)) tree_[k] += d;
  }
  double total() const {
    double s = 0;
    for (std::size_t k = tree_.size() - 1; k > 0; k -= k & (~k + 1)) s += tree_[k];
    return s;
  }
  // Smallest i with prefix sum > u.
  std::size_t select(double u) const {
    std::size_t pos = 0, step = 1;
    while (step * 2 < tree_.size()) step *= 2;
    for (; step > 0; step /= 2)
      if (pos + step < tree_.size() && tree_[pos + step] <= u) {
        pos += step;
        u -= tree_[pos];
      }
    return std::min(pos, value_.size() - 1);
  }

 private:
  std::vector<double> tree_, value_;
};

}  // namespace

std::vector<double> uniformEdges(double min, double max, std::size_t classes) {
  std::vector<double> e(classes + 1);
  for (std::size_t i = 0; i <= classes; ++i) e[i] = min + (max - min) * static_cast<double>(i) / classes;
  return e;
}

Summary writeDemH5(const std::filesystem::path& path, const Experiment& e, const Kernel& k) {
  std::unique_ptr<gsl_rng, decltype(&gsl_rng_free)> rng(gsl_rng_alloc(gsl_rng_mt19937), gsl_rng_free);
  gsl_rng_set(rng.get(), e.seed);
  std::vector<double> ar;
  std::vector<long long> id;
  ar.reserve(e.particles * 8);
  for (std::size_t i = 0; i < e.particles; ++i) {
    double a;
    do a = e.ar_mean + gsl_ran_gaussian(rng.get(), e.ar_sd);
    while (a < 1.0);
    ar.push_back(a);
    id.push_back(static_cast<long long>(i + 1));
  }
  long long next_id = static_cast<long long>(e.particles) + 1;
  auto weight = [&](double a) { return a > 2.0 ? k.A * std::exp(k.c * a) : 0.0; };
  WeightTree tree(e.particles * 8);
  for (std::size_t i = 0; i < ar.size(); ++i) tree.set(i, weight(ar[i]));

  struct Event {
    double t, W;
    long long parent_id;
    double L, AR, L1, L2, y;
  };
  std::vector<Event> events;
  const std::size_t C = e.edges.size() - 1;
  std::vector<double> hist_t, hist_W, counts;
  auto histogram = [&](double t) {
    hist_t.push_back(e.t_enable + t);
    hist_W.push_back(e.dWdt * t);
    std::vector<double> row(C, 0.0);
    for (double a : ar) {
      const auto it = std::upper_bound(e.edges.begin(), e.edges.end(), a);
      if (it != e.edges.begin() && it != e.edges.end()) row[static_cast<std::size_t>(it - e.edges.begin() - 1)] += 1;
    }
    counts.insert(counts.end(), row.begin(), row.end());
  };

  double W = 0;
  const double q = k.p + 1;
  histogram(0.0);
  for (std::size_t out = 1; out < e.output_times.size(); ++out) {
    const double W_out = e.dWdt * e.output_times[out];
    while (true) {
      const double total = tree.total();
      if (!(total > 0)) break;
      // Next event of the inhomogeneous Poisson process with intensity total W^p.
      const double W_next = std::pow(std::pow(W, q) + q * gsl_ran_exponential(rng.get(), 1.0) / total, 1.0 / q);
      if (W_next > W_out) break;
      W = W_next;
      const std::size_t i = tree.select(gsl_rng_uniform(rng.get()) * total);
      const double a = ar[i], lo = 1.0 / a, hi = 1.0 - 1.0 / a;
      double y;
      do y = k.mean + gsl_ran_gaussian(rng.get(), k.sd);
      while (y < lo || y > hi);
      const double L = 2 * e.radius * a;
      events.push_back({e.t_enable + W / e.dWdt, W, id[i], L, a, y * L, (1 - y) * L, y});
      ar[i] = y * a;
      id[i] = next_id++;
      if (ar.size() == tree.capacity()) throw std::runtime_error("synthetic: too many fragments");
      ar.push_back((1 - y) * a);
      id.push_back(next_id++);
      tree.set(i, weight(ar[i]));
      tree.set(ar.size() - 1, weight(ar.back()));
    }
    W = W_out;
    histogram(e.output_times[out]);
  }

  h5::Writer w(path);
  nlohmann::json scene = {{"synthetic", true},
                          {"kernel", {{"A", k.A}, {"p", k.p}, {"c", k.c}, {"mean", k.mean}, {"sd", k.sd}}},
                          {"particles", e.particles}, {"ar_mean", e.ar_mean}, {"ar_sd", e.ar_sd},
                          {"radius", e.radius}, {"dWdt", e.dWdt}, {"seed", e.seed}};
  auto ev = w.group("events");
  ev.attribute("breakage_enabled_time", e.t_enable);
  ev.attribute("breakage_enabled_work", 0.0);
  auto col = [&](const char* name, auto get, const char* units) {
    std::vector<double> v;
    for (const auto& x : events) v.push_back(get(x));
    ev.column(name, v, units);
  };
  col("time", [](const Event& x) { return x.t; }, "s");
  col("work", [](const Event& x) { return x.W; }, "1");
  col("parent_length", [](const Event& x) { return x.L; }, "m");
  col("parent_ar", [](const Event& x) { return x.AR; }, "1");
  col("daughter_length_1", [](const Event& x) { return x.L1; }, "m");
  col("daughter_length_2", [](const Event& x) { return x.L2; }, "m");
  col("cut_fraction", [](const Event& x) { return x.y; }, "1");
  for (const char* zero : {"x", "y", "z"}) col(zero, [](const Event&) { return 0.0; }, "m");
  for (const char* zero : {"sigma_max", "tau_max"}) col(zero, [](const Event&) { return 0.0; }, "Pa");
  std::vector<long long> step, parent, mode;
  for (std::size_t i = 0; i < events.size(); ++i) {
    step.push_back(static_cast<long long>(i));
    parent.push_back(events[i].parent_id);
    mode.push_back(1);
  }
  ev.column("step", step, "1");
  ev.column("parent_id", parent, "1");
  ev.column("mode", mode, "1", "1: tensile, 2: shear");
  auto h = w.group("histograms");
  h.column("time", hist_t, "s");
  h.column("work", hist_W, "1");
  h.column("edges", e.edges, "1", "aspect-ratio class edges");
  h.matrix("counts", counts, hist_t.size(), C, "1", "particles per aspect-ratio class (time x class)");
  auto prov = w.group("provenance");
  prov.attribute("program", std::string("needle synthetic breakage (tests)"));
  prov.attribute("scene_sha256", sha256Hex(scene.dump()));
  prov.text("scene_json", scene.dump());
  w.commit();
  return {events.size(), ar.size()};
}

}  // namespace needle::synthetic
