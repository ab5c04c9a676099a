// See StressRecord.hpp.
#include "dem/breakage/StressRecord.hpp"

#include <algorithm>

namespace needle::dem {

StressRecord::StressRecord(StressRecordOptions o) : o_(std::move(o)) {}

void StressRecord::add(double time, double work, std::span<const double> ratios) {
  const std::size_t bins = o_.edges.size() - 1;
  std::vector<double> row(bins, 0.0);
  double sum = 0, largest = 0, above = 0;
  for (double r : ratios) {
    sum += r;
    largest = std::max(largest, r);
    const auto it = std::upper_bound(o_.edges.begin(), o_.edges.end(), r);
    if (it == o_.edges.end()) {
      above += 1;
    } else if (it != o_.edges.begin()) {
      row[static_cast<std::size_t>(it - o_.edges.begin() - 1)] += 1;
    }
  }
  const double n = static_cast<double>(ratios.size());
  rows_.append({time, work, n > 0 ? sum / n : 0.0, largest, n, above});
  counts_.insert(counts_.end(), row.begin(), row.end());
}

void StressRecord::write(const h5::Group& g) const {
  g.attribute("every", static_cast<long long>(o_.every));
  g.attribute("reference", std::string(o_.reference > 0 ? "breakage.stress_reference (Pa), attribute reference_stress"
                                                        : "each particle's tensile strength"));
  g.attribute("reference_stress", o_.reference);
  g.attribute("note", std::string("sigma: the largest tensile stress over a particle's planes (paper Eq. 3), "
                                  "from the contacts of the step, before that step's breaks"));
  rows_.write(g);
  const std::size_t bins = o_.edges.size() - 1;
  g.column("edges", o_.edges, "1", "edges of sigma/reference");
  g.matrix("counts", counts_, counts_.size() / std::max<std::size_t>(bins, 1), bins, "1", "particles per bin (row x bin)");
}

void StressRecord::save(ArchiveWriter& a) const {
  rows_.save(a);
  a.put(counts_);
}

void StressRecord::load(ArchiveReader& a) {
  rows_.load(a);
  a.get(counts_);
}

}  // namespace needle::dem
