// See ZiffMcGrady.hpp.
#include "oracles/ZiffMcGrady.hpp"

#include <gsl/gsl_integration.h>
#include <gsl/gsl_sf_gamma.h>

#include <cmath>
#include <stdexcept>

namespace needle::oracles {

double ZiffMcGradyDelta::density(double x, double t) const {
  return x < l ? std::exp(-x * t) * (2 * t + t * t * (l - x)) : 0.0;
}

// F(x) = −e^{−xt}(1 + t(l − x)) is an antiderivative of the continuous part.
double ZiffMcGradyDelta::numberIn(double a, double b, double t) const {
  auto F = [&](double x) { return -std::exp(-x * t) * (1 + t * (l - x)); };
  return F(std::min(b, l)) - F(std::min(a, l));
}

double ZiffMcGradyDelta::deltaWeight(double t) const { return std::exp(-l * t); }

double ZiffMcGradyDelta::moment(int k, double t) const {
  struct P { const ZiffMcGradyDelta* z; int k; double t; } p{this, k, t};
  gsl_function f;
  f.function = [](double x, void* v) {
    auto* q = static_cast<P*>(v);
    return std::pow(x, q->k) * q->z->density(x, q->t);
  };
  f.params = &p;
  gsl_integration_workspace* w = gsl_integration_workspace_alloc(1000);
  double result = 0, err = 0;
  const int status = gsl_integration_qags(&f, 0.0, l, 0.0, 1e-13, 1000, w, &result, &err);
  gsl_integration_workspace_free(w);
  if (status) throw std::runtime_error("Ziff-McGrady moment: quadrature failed");
  return result + std::pow(l, k) * deltaWeight(t);
}

double ZiffMcGradyExponential::density(double x, double t) const {
  return (1 + t) * (1 + t) * std::exp(-x * (1 + t));
}

double ZiffMcGradyExponential::numberIn(double a, double b, double t) const {
  return (1 + t) * (std::exp(-a * (1 + t)) - std::exp(-b * (1 + t)));
}

double ZiffMcGradyExponential::moment(int k, double t) const {
  return gsl_sf_fact(static_cast<unsigned>(k)) * std::pow(1 + t, 1 - k);
}

}  // namespace needle::oracles
