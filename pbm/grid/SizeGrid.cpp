// See SizeGrid.hpp.
#include "pbm/grid/SizeGrid.hpp"

#include <cmath>

namespace needle::pbm {

std::string toString(SizeVariable v) { return v == SizeVariable::AspectRatio ? "aspect_ratio" : "length"; }
std::string unitsOf(SizeVariable v) { return v == SizeVariable::AspectRatio ? "1" : "m"; }

SizeGrid SizeGrid::fromEdges(SizeVariable v, std::vector<double> edges, bool geometric_pivots) {
  SizeGrid g;
  g.variable = v;
  g.edges = std::move(edges);
  for (std::size_t i = 0; i + 1 < g.edges.size(); ++i)
    g.pivots.push_back(geometric_pivots ? std::sqrt(g.edges[i] * g.edges[i + 1])
                                        : 0.5 * (g.edges[i] + g.edges[i + 1]));
  return g;
}

SizeGrid SizeGrid::uniform(SizeVariable v, double min, double max, std::size_t classes) {
  std::vector<double> e(classes + 1);
  for (std::size_t i = 0; i <= classes; ++i) e[i] = min + (max - min) * static_cast<double>(i) / classes;
  e[classes] = max;
  return fromEdges(v, std::move(e), false);
}

SizeGrid SizeGrid::geometric(SizeVariable v, double min, double max, std::size_t classes) {
  std::vector<double> e(classes + 1);
  const double r = std::log(max / min);
  for (std::size_t i = 0; i <= classes; ++i) e[i] = min * std::exp(r * static_cast<double>(i) / classes);
  e[0] = min;
  e[classes] = max;
  return fromEdges(v, std::move(e), true);
}

SizeGrid SizeGrid::fromJson(const JsonInput& j) {
  j.allowOnly({"variable", "spacing", "min", "max", "classes", "edges", "pivots"});
  const SizeVariable v = j.at("variable").oneOf({"aspect_ratio", "length"}) == "length"
                             ? SizeVariable::Length
                             : SizeVariable::AspectRatio;
  const std::string spacing = j.at("spacing").oneOf({"uniform", "geometric", "edges"});
  SizeGrid g;
  if (spacing == "edges") {
    for (const char* k : {"min", "max", "classes"})
      if (j.has(k)) j.at(k).fail("not used with \"spacing\": \"edges\" (the edges give the grid)");
    const auto e = j.at("edges").numbers();
    if (e.size() < 3) j.at("edges").fail("needs at least 3 edges (2 classes), got " + std::to_string(e.size()));
    for (std::size_t i = 0; i < e.size(); ++i) {
      if (e[i] < 0) j.at("edges").at(i).fail("must be >= 0");
      if (i > 0 && !(e[i] > e[i - 1])) j.at("edges").at(i).fail("edges must increase strictly");
    }
    g = fromEdges(v, e, false);
  } else {
    if (j.has("edges")) j.at("edges").fail("only used with \"spacing\": \"edges\"");
    const double min = spacing == "geometric" ? j.at("min").positive() : j.at("min").nonNegative();
    const double max = j.at("max").number();
    if (!(max > min)) j.at("max").fail("must be > min (" + std::to_string(min) + ")");
    const long n = j.at("classes").integer();
    if (n < 2) j.at("classes").fail("a grid needs at least 2 classes, got " + std::to_string(n));
    if (n > 100000) j.at("classes").fail("at most 100000 classes, got " + std::to_string(n));
    g = spacing == "uniform" ? uniform(v, min, max, static_cast<std::size_t>(n))
                             : geometric(v, min, max, static_cast<std::size_t>(n));
  }
  if (auto p = j.find("pivots")) {
    const auto pv = p->numbers();
    if (pv.size() != g.size())
      p->fail("needs one pivot per class (" + std::to_string(g.size()) + "), got " + std::to_string(pv.size()));
    for (std::size_t i = 0; i < pv.size(); ++i)
      if (!(pv[i] >= g.edges[i] && pv[i] <= g.edges[i + 1]) || (i > 0 && !(pv[i] > pv[i - 1])))
        p->at(i).fail("must lie inside class " + std::to_string(i) + " [" + std::to_string(g.edges[i]) + ", " +
                      std::to_string(g.edges[i + 1]) + "] and above the previous pivot");
    g.pivots = pv;
  }
  if (!(g.pivots.front() > 0)) j.fail("the smallest pivot must be > 0 (a class of size 0 holds no length)");
  return g;
}

}  // namespace needle::pbm
