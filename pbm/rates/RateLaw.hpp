// Specific breakage rate S_i of every class, possibly a function of dimensionless work W.
#pragma once
#include <nlohmann/json.hpp>

#include <limits>
#include <memory>
#include <span>
#include <string>

#include "common/json/JsonInput.hpp"
#include "pbm/grid/SizeGrid.hpp"

namespace needle::pbm {

class RateLaw {
 public:
  enum class Per { Time, Work };  // S in 1/s, or per unit dimensionless work W (paper Eq. 12)
  explicit RateLaw(Per per) : per_(per) {}
  virtual ~RateLaw() = default;

  Per per() const { return per_; }
  // S_i at every pivot of the grid the law was built for, at dimensionless work W >= 0.
  virtual void evaluate(double W, std::span<double> S) const = 0;
  virtual bool dependsOnWork() const = 0;
  virtual double maxWork() const { return std::numeric_limits<double>::infinity(); }
  // False where S grows without bound as W -> 0 (a negative power of W, as DEM fits can give):
  // a run must then start at W0 > 0.
  virtual bool finiteAtZeroWork() const { return true; }
  virtual std::string form() const = 0;

 private:
  Per per_;
};

// Builds the law a kernels file names (`/rate/form`) for the pivots of `grid`.
std::unique_ptr<RateLaw> makeRateLaw(const JsonInput& rate, const SizeGrid& grid);

std::string toString(RateLaw::Per p);

}  // namespace needle::pbm
