// A kernels file (schema shared with needle-extract, see DESIGN.md): the rate law, the
// daughter distribution, the size variable and the definition of dimensionless work.
#pragma once
#include <nlohmann/json.hpp>

#include <filesystem>
#include <memory>
#include <string>

#include "common/json/JsonInput.hpp"
#include "pbm/discretisation/BreakageMatrix.hpp"
#include "pbm/rates/RateLaw.hpp"

namespace needle::pbm {

inline constexpr const char* kKernelsSchema = "needlebreak.kernels/1";

struct KernelsFile {
  std::filesystem::path path;
  nlohmann::json json;  // as read; the owner of what the JsonInput views point into
  SizeVariable variable = SizeVariable::AspectRatio;

  static KernelsFile load(const std::filesystem::path& path);
  static KernelsFile fromJson(nlohmann::json j, const std::string& name);  // for in-memory kernels
  JsonInput root() const { return JsonInput(json, path.string(), ""); }
};

// What a kernels file becomes on a particular grid.
struct Kernels {
  std::unique_ptr<RateLaw> rate;
  BreakageMatrix daughters;
};

Kernels buildKernels(const KernelsFile& file, const SizeGrid& grid, BelowGrid rule);

}  // namespace needle::pbm
