// Ziff & McGrady (1985), J. Phys. A 18, 3027: exact solutions of the continuous linear
// breakage equation with S(x) = x and uniform binary daughters b(x|y) = 2/y. Independent of
// the PBM code; the tests compare the discretisation against these.
#pragma once

namespace needle::oracles {

// Start n0 = δ(x − l): n = e^{−xt}[δ(x − l) + (2t + t²(l − x)) H(l − x)].
struct ZiffMcGradyDelta {
  double l;
  double density(double x, double t) const;          // continuous part, x < l
  double numberIn(double a, double b, double t) const;  // continuous part in [a, b], b <= l
  double deltaWeight(double t) const;                 // e^{−lt}
  double moment(int k, double t) const;               // ∫ x^k n dx including the delta (GSL QAGS)
  double M0(double t) const { return 1.0 + l * t; }
};

// Start n0 = e^{−x}: n = (1 + t)² e^{−x(1 + t)}.
struct ZiffMcGradyExponential {
  double density(double x, double t) const;
  double numberIn(double a, double b, double t) const;
  double moment(int k, double t) const;  // k! (1+t)^{1−k}
};

}  // namespace needle::oracles
