// See ClassOccupancy.hpp.
#include "coupling/occupancy/ClassOccupancy.hpp"

#include <algorithm>
#include <cmath>

#include "common/errors/InputError.hpp"

namespace needle::coupling {

std::size_t ClassGrid::locate(double ar) const {
  if (!(ar >= edges.front()) || !(ar < edges.back())) return npos;
  return static_cast<std::size_t>(std::upper_bound(edges.begin(), edges.end(), ar) - edges.begin() - 1);
}

ClassGrid analysisGrid(const DemBreakageLog& log, const std::vector<double>& edges) {
  ClassGrid g;
  g.edges = edges.empty() ? log.edges : edges;
  if (g.edges.size() < 2) throw InputError("class edges: need at least 2");
  for (std::size_t i = 0; i + 1 < g.edges.size(); ++i) {
    if (!(g.edges[i + 1] > g.edges[i])) throw InputError("class edges: must increase strictly");
    g.pivots.push_back(0.5 * (g.edges[i] + g.edges[i + 1]));
  }
  for (double e : g.edges) {
    const bool found = std::any_of(log.edges.begin(), log.edges.end(),
                                   [&](double h) { return std::abs(h - e) <= 1e-9 * std::max(1.0, std::abs(e)); });
    if (!found)
      throw InputError(log.path.string() + ": /histograms/edges: class edge " + std::to_string(e) +
                       " is not a histogram edge (choose classes that merge histogram classes)");
  }
  g.from_histogram.assign(log.classes(), ClassGrid::npos);
  for (std::size_t h = 0; h < log.classes(); ++h) g.from_histogram[h] = g.locate(0.5 * (log.edges[h] + log.edges[h + 1]));
  return g;
}

double Occupancy::exposureWp(std::size_t m, std::size_t c, double p) const {
  const double q = p + 1;
  double s = 0;
  for (const auto& seg : segments[at(m, c)]) s += seg.n * (std::pow(seg.Wb, q) - std::pow(seg.Wa, q)) / q;
  return s;
}

// d/dp of (Wb^q − Wa^q)/q with q = p + 1: ((Wb^q ln Wb − Wa^q ln Wa) q − (Wb^q − Wa^q)) / q².
double Occupancy::exposureWpDerivative(std::size_t m, std::size_t c, double p) const {
  const double q = p + 1;
  auto wlnw = [q](double w) { return w > 0 ? std::pow(w, q) * std::log(w) : 0.0; };
  double s = 0;
  for (const auto& seg : segments[at(m, c)]) {
    const double diff = std::pow(seg.Wb, q) - std::pow(seg.Wa, q);
    s += seg.n * ((wlnw(seg.Wb) - wlnw(seg.Wa)) * q - diff) / (q * q);
  }
  return s;
}

Occupancy reconstructOccupancy(const DemBreakageLog& log, const ClassGrid& grid, const OccupancyOptions& o) {
  if (o.outputs_per_interval < 1) throw InputError("the interval must span at least one output");
  Occupancy occ;
  occ.grid = grid;
  const std::size_t C = grid.size();
  occ.daughters.assign(C * C, 0.0);
  const double origin = log.enabled_work;
  auto merged = [&](std::size_t row) {
    std::vector<double> n(C, 0.0);
    for (std::size_t h = 0; h < log.classes(); ++h)
      if (grid.from_histogram[h] != ClassGrid::npos) n[grid.from_histogram[h]] += log.count(row, h);
    return n;
  };
  std::size_t next_event = 0;
  for (std::size_t k0 = 0; k0 + o.outputs_per_interval < log.outputs(); k0 += o.outputs_per_interval) {
    const std::size_t k1 = k0 + o.outputs_per_interval;
    const double Wa = log.hist_work[k0] - origin, Wb = log.hist_work[k1] - origin;
    // Events up to the start of the interval belong to earlier (or unused) intervals.
    while (next_event < log.events.size() && log.events[next_event].work - origin <= Wa) ++next_event;
    if (Wa < o.work_min - 1e-12 || Wb > o.work_max + 1e-12) continue;
    const std::size_t m = occ.W_start.size();
    occ.W_start.push_back(std::max(Wa, 0.0));
    occ.W_end.push_back(std::max(Wb, 0.0));
    occ.t_start.push_back(log.hist_time[k0]);
    occ.t_end.push_back(log.hist_time[k1]);
    occ.events.resize((m + 1) * C, 0.0);
    occ.exposure_t.resize((m + 1) * C, 0.0);
    occ.exposure_W.resize((m + 1) * C, 0.0);
    occ.segments.resize((m + 1) * C);
    std::vector<double> n = merged(k0);
    double m0 = 0, m1 = 0;
    for (std::size_t c = 0; c < C; ++c) {
      m0 += n[c];
      m1 += n[c] * grid.pivots[c];
    }
    occ.mean_ar.push_back(m0 > 0 ? m1 / m0 : 0.0);
    std::vector<double> since_W(C, occ.W_start[m]), since_t(C, log.hist_time[k0]);
    auto close = [&](std::size_t c, double W, double t) {
      const double w0 = std::max(since_W[c], 0.0), w1 = std::max(W, 0.0);
      if (n[c] != 0 && (w1 > w0 || t > since_t[c])) {
        occ.segments[occ.at(m, c)].push_back({w0, w1, since_t[c], t, n[c]});
        occ.exposure_W[occ.at(m, c)] += n[c] * (w1 - w0);
        occ.exposure_t[occ.at(m, c)] += n[c] * (t - since_t[c]);
      }
      since_W[c] = W;
      since_t[c] = t;
    };
    for (; next_event < log.events.size() && log.events[next_event].work - origin <= Wb; ++next_event) {
      const BreakageEvent& e = log.events[next_event];
      const double W = e.work - origin;
      const std::size_t cp = grid.locate(e.parent_ar);
      const std::size_t c1 = grid.locate(e.daughter_ar_1), c2 = grid.locate(e.daughter_ar_2);
      for (std::size_t c : {cp, c1, c2})
        if (c != ClassGrid::npos) close(c, W, e.time);
      if (cp == ClassGrid::npos) {
        ++occ.events_outside_grid;
      } else {
        n[cp] -= 1;
        occ.events[occ.at(m, cp)] += 1;
        for (std::size_t c : {c1, c2})
          if (c != ClassGrid::npos) occ.daughters[c * C + cp] += 1;
        occ.fractions.push_back(e.cut_fraction);
        occ.fraction_parent_ar.push_back(e.parent_ar);
        ++occ.events_used;
      }
      for (std::size_t c : {c1, c2})
        if (c != ClassGrid::npos) n[c] += 1;
    }
    for (std::size_t c = 0; c < C; ++c) close(c, occ.W_end[m], log.hist_time[k1]);
    const std::vector<double> end = merged(k1);
    for (std::size_t c = 0; c < C; ++c) occ.max_mismatch = std::max(occ.max_mismatch, std::abs(end[c] - n[c]));
  }
  return occ;
}

}  // namespace needle::coupling
