// The classes of the population balance: edges, pivots and the size variable they measure.
#pragma once
#include <string>
#include <vector>

#include "common/json/JsonInput.hpp"

namespace needle::pbm {

enum class SizeVariable { AspectRatio, Length };

std::string toString(SizeVariable v);  // "aspect_ratio" | "length"
std::string unitsOf(SizeVariable v);   // "1" | "m"

struct SizeGrid {
  SizeVariable variable = SizeVariable::AspectRatio;
  std::vector<double> edges;   // n + 1, strictly increasing
  std::vector<double> pivots;  // n, edges[i] <= pivots[i] <= edges[i + 1], strictly increasing

  std::size_t size() const { return pivots.size(); }
  double width(std::size_t i) const { return edges[i + 1] - edges[i]; }

  static SizeGrid uniform(SizeVariable v, double min, double max, std::size_t classes);
  static SizeGrid geometric(SizeVariable v, double min, double max, std::size_t classes);
  // Pivots at the centres (uniform) or geometric means (geometric) unless given.
  static SizeGrid fromEdges(SizeVariable v, std::vector<double> edges, bool geometric_pivots);

  // {"variable", "spacing": "uniform"|"geometric"|"edges", "min", "max", "classes", "edges", "pivots"}
  static SizeGrid fromJson(const JsonInput& j);
};

}  // namespace needle::pbm
