// What produced an output: the resolved inputs as canonical JSON with their SHA-256, the
// code version, library versions, the command line, the seed. Written to /provenance.
#pragma once
#include <nlohmann/json.hpp>

#include <filesystem>
#include <map>
#include <optional>
#include <string>

#include "common/hdf5/H5File.hpp"

namespace needle {

class Provenance {
 public:
  Provenance(std::string program, int argc, const char* const* argv);

  // A JSON input: the file's own hash and the hash of its canonical (sorted, compact) form.
  void addJsonInput(const std::string& role, const std::filesystem::path& file, const nlohmann::json& resolved);
  // Any other input file (HDF5 from an upstream stage): its hash, and the provenance it carries.
  void addFileInput(const std::string& role, const std::filesystem::path& file,
                    const std::string& upstream_provenance_json = "");
  void setLibrary(const std::string& name, const std::string& version) { libraries_[name] = version; }
  void setSeed(unsigned long long seed) { seed_ = seed; }
  void setNote(const std::string& key, const std::string& value) { notes_[key] = value; }

  nlohmann::json toJson() const;
  void write(const h5::Group& group) const;  // attributes plus a `json` text dataset

  static std::string canonical(const nlohmann::json& j) { return j.dump(); }
  static std::string codeVersion();

 private:
  std::string program_;
  std::string command_line_;
  std::string created_utc_;
  std::string host_;
  nlohmann::json inputs_ = nlohmann::json::array();
  std::map<std::string, std::string> libraries_;
  std::map<std::string, std::string> notes_;
  std::optional<unsigned long long> seed_;
};

}  // namespace needle
