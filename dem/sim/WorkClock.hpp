// The dimensionless work W = ∫ ω σ_lid/σ_Y dt since breakage was enabled (paper Eq. 11, ω in
// rad/s): the abscissa of the breakage records. The run driver advances it; effects read it.
#pragma once

namespace needle::dem {

class WorkClock {
 public:
  double work() const { return w_; }
  void set(double w) { w_ = w; }
  void add(double dw) { w_ += dw; }

 private:
  double w_ = 0;
};

}  // namespace needle::dem
