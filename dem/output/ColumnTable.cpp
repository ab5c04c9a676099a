// See ColumnTable.hpp.
#include "dem/output/ColumnTable.hpp"

#include <stdexcept>

namespace needle::dem {

void ColumnTable::append(const std::vector<double>& row) {
  if (row.size() != columns_.size()) throw std::logic_error("ColumnTable: row has the wrong number of values");
  for (std::size_t c = 0; c < row.size(); ++c) data_[c].push_back(row[c]);
}

const std::vector<double>& ColumnTable::column(const std::string& name) const {
  for (std::size_t c = 0; c < columns_.size(); ++c)
    if (columns_[c].name == name) return data_[c];
  throw std::logic_error("ColumnTable: no column " + name);
}

void ColumnTable::write(const h5::Group& g) const {
  for (std::size_t c = 0; c < columns_.size(); ++c) {
    const Column& col = columns_[c];
    if (col.integer) {
      std::vector<long long> v(data_[c].begin(), data_[c].end());
      g.column(col.name, v, col.units, col.description);
    } else {
      g.column(col.name, data_[c], col.units, col.description);
    }
  }
}

void ColumnTable::save(ArchiveWriter& a) const {
  a.put(static_cast<std::uint64_t>(data_.size()));
  for (const auto& d : data_) a.put(d);
}

void ColumnTable::load(ArchiveReader& a) {
  std::uint64_t n = 0;
  a.get(n);
  if (n != data_.size()) throw std::runtime_error("checkpoint: table has a different number of columns");
  for (auto& d : data_) a.get(d);
}

}  // namespace needle::dem
