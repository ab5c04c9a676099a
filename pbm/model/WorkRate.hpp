// Dimensionless work done on the bed, W = W0 + omega t sigma_lid / sigma_Y (paper Eq. 11),
// with omega in rad/s; its rate dW/dt converts rates per unit work into rates per second.
// W0 is the work already done at t = 0 (a PBM run that continues a DEM run), normally 0.
#pragma once
#include <numbers>

#include "common/json/JsonInput.hpp"

namespace needle::pbm {

struct WorkRate {
  double omega_rad_s = 0;            // impeller speed, rad/s
  double stress_ratio = 0;           // sigma_lid / sigma_Y
  double work_at_start = 0;          // W0, dimensionless
  double dWdt() const { return omega_rad_s * stress_ratio; }  // 1/s
  double work(double t) const { return work_at_start + dWdt() * t; }

  // {"omega_rad_s" | "omega_rpm", "sigma_lid_over_sigma_y", "work_at_start"}; RPM is converted
  // to rad/s.
  static WorkRate fromJson(const JsonInput& j) {
    j.allowOnly({"omega_rad_s", "omega_rpm", "sigma_lid_over_sigma_y", "work_at_start", "notes"});
    WorkRate w;
    if (j.has("omega_rad_s") == j.has("omega_rpm"))
      j.fail("give the impeller speed once, as \"omega_rad_s\" or \"omega_rpm\"");
    w.omega_rad_s = j.has("omega_rad_s") ? j.at("omega_rad_s").positive()
                                         : j.at("omega_rpm").positive() * 2.0 * std::numbers::pi / 60.0;
    w.stress_ratio = j.at("sigma_lid_over_sigma_y").positive();
    if (auto w0 = j.find("work_at_start")) w.work_at_start = w0->nonNegative();
    return w;
  }
};

}  // namespace needle::pbm
