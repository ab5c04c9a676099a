// Rows of named numeric columns collected during a run (the series, the breakage events),
// written to an HDF5 group as one column dataset each, with units; integer columns as int64.
#pragma once
#include <string>
#include <vector>

#include "common/hdf5/H5File.hpp"
#include "dem/checkpoint/Archive.hpp"

namespace needle::dem {

struct Column {
  std::string name, units, description;
  bool integer = false;
};

class ColumnTable {
 public:
  ColumnTable() = default;
  explicit ColumnTable(std::vector<Column> columns) : columns_(std::move(columns)), data_(columns_.size()) {}
  void append(const std::vector<double>& row);
  std::size_t rows() const { return data_.empty() ? 0 : data_[0].size(); }
  const std::vector<double>& column(const std::string& name) const;
  void write(const h5::Group& g) const;
  void save(ArchiveWriter& a) const;
  void load(ArchiveReader& a);

 private:
  std::vector<Column> columns_;
  std::vector<std::vector<double>> data_;
};

}  // namespace needle::dem
