// See DemBreakageLog.hpp.
#include "coupling/demfile/DemBreakageLog.hpp"

#include <algorithm>
#include <cmath>

#include "common/errors/InputError.hpp"
#include "common/hdf5/H5File.hpp"
#include "common/provenance/Sha256.hpp"

namespace needle::coupling {

namespace {
[[noreturn]] void bad(const std::filesystem::path& p, const std::string& where, const std::string& what) {
  throw InputError(p.string() + ": " + where + ": " + what);
}
}  // namespace

DemBreakageLog DemBreakageLog::read(const std::filesystem::path& path) {
  h5::Reader r(path);
  DemBreakageLog log;
  log.path = path;
  log.file_sha256 = sha256OfFile(path);
  if (r.exists("/provenance/json")) log.provenance_json = r.text("/provenance/json");
  if (r.hasAttribute("/provenance", "scene_sha256")) log.scene_sha256 = r.stringAttribute("/provenance", "scene_sha256");
  log.hist_time = r.doubles("/histograms/time");
  log.hist_work = r.doubles("/histograms/work");
  log.edges = r.doubles("/histograms/edges");
  const auto shape = r.shape("/histograms/counts");
  log.counts = r.doubles("/histograms/counts");
  const std::size_t T = log.hist_time.size();
  if (T < 2) bad(path, "/histograms/time", "needs at least two output times to define an interval, has " + std::to_string(T));
  if (log.hist_work.size() != T) bad(path, "/histograms/work", "must have one value per output time (" + std::to_string(T) + ")");
  if (log.edges.size() < 2) bad(path, "/histograms/edges", "needs at least 2 edges");
  for (std::size_t i = 1; i < log.edges.size(); ++i)
    if (!(log.edges[i] > log.edges[i - 1])) bad(path, "/histograms/edges", "must increase strictly (at " + std::to_string(i) + ")");
  if (shape.size() != 2 || shape[0] != T || shape[1] != log.classes())
    bad(path, "/histograms/counts", "must be " + std::to_string(T) + " x " + std::to_string(log.classes()) + " (time x class)");
  for (std::size_t k = 0; k < T; ++k) {
    if (k > 0 && !(log.hist_time[k] > log.hist_time[k - 1])) bad(path, "/histograms/time", "must increase strictly (row " + std::to_string(k) + ")");
    if (k > 0 && log.hist_work[k] < log.hist_work[k - 1]) bad(path, "/histograms/work", "must not decrease (row " + std::to_string(k) + ")");
  }
  for (std::size_t i = 0; i < log.counts.size(); ++i)
    if (!std::isfinite(log.counts[i]) || log.counts[i] < 0)
      bad(path, "/histograms/counts", "row " + std::to_string(i / log.classes()) + ", class " + std::to_string(i % log.classes()) +
                                         ": counts must be finite and >= 0");

  if (!r.exists("/events/work")) bad(path, "/events", "no breakage events group (was breakage enabled in the scene?)");
  const auto t = r.doubles("/events/time"), w = r.doubles("/events/work"), L = r.doubles("/events/parent_length"),
             ar = r.doubles("/events/parent_ar"), l1 = r.doubles("/events/daughter_length_1"),
             l2 = r.doubles("/events/daughter_length_2"), y = r.doubles("/events/cut_fraction");
  const auto pid = r.integers("/events/parent_id");
  const std::size_t E = w.size();
  std::vector<double> ar1, ar2;
  if (r.exists("/events/daughter_ar_1") && r.exists("/events/daughter_ar_2")) {
    ar1 = r.doubles("/events/daughter_ar_1");
    ar2 = r.doubles("/events/daughter_ar_2");
    if (ar1.size() != E || ar2.size() != E) bad(path, "/events/daughter_ar_1", "needs one row per event, like /events/work");
  } else {
    for (std::size_t i = 0; i < E && i < L.size() && i < l1.size() && i < l2.size() && i < ar.size(); ++i) {
      ar1.push_back(ar[i] * l1[i] / L[i]);
      ar2.push_back(ar[i] * l2[i] / L[i]);
    }
    ar1.resize(E);
    ar2.resize(E);
  }
  for (const auto& [name, n] : {std::pair{"time", t.size()}, {"parent_length", L.size()}, {"parent_ar", ar.size()},
                                {"daughter_length_1", l1.size()}, {"daughter_length_2", l2.size()},
                                {"cut_fraction", y.size()}, {"parent_id", pid.size()}})
    if (n != E) bad(path, std::string("/events/") + name, "has " + std::to_string(n) + " rows, /events/work has " + std::to_string(E));
  log.events.reserve(E);
  for (std::size_t i = 0; i < E; ++i) {
    const std::string row = "row " + std::to_string(i);
    for (const auto& [name, v] : {std::pair{"time", t[i]}, {"work", w[i]}, {"parent_length", L[i]}, {"parent_ar", ar[i]},
                                  {"daughter_length_1", l1[i]}, {"daughter_length_2", l2[i]}, {"cut_fraction", y[i]}})
      if (!std::isfinite(v)) bad(path, std::string("/events/") + name, row + ": not a finite number");
    if (!(L[i] > 0) || !(ar[i] >= 1.0 - 1e-12)) bad(path, "/events/parent_ar", row + ": a parent needs L > 0 and AR >= 1");
    if (!(l1[i] > 0 && l2[i] > 0) || std::abs(l1[i] + l2[i] - L[i]) > 1e-9 * L[i])
      bad(path, "/events/daughter_length_1", row + ": daughter lengths must be > 0 and add up to the parent length");
    if (!(y[i] > 0 && y[i] < 1)) bad(path, "/events/cut_fraction", row + ": must lie in (0, 1)");
    if (!(ar1[i] >= 1.0 - 1e-12) || !(ar2[i] >= 1.0 - 1e-12)) bad(path, "/events/daughter_ar_1", row + ": daughters need AR >= 1");
    log.events.push_back({t[i], w[i], L[i], ar[i], l1[i], l2[i], y[i], pid[i], ar1[i], ar2[i]});
  }
  std::stable_sort(log.events.begin(), log.events.end(), [](const auto& a, const auto& b) { return a.work < b.work; });
  if (r.hasAttribute("/events", "breakage_enabled_work")) log.enabled_work = r.numberAttribute("/events", "breakage_enabled_work");
  return log;
}

}  // namespace needle::coupling
