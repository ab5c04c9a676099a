// See SerialVectorOps.hpp. Each operation has the semantics of its nvector_serial namesake
// (SUNDIALS 6.4 src/nvector/serial/nvector_serial.c, and the N_Vector chapter of the user
// guide), element by element, so an output may alias an input.
#include "pbm/solver/SerialVectorOps.hpp"

#include <cfloat>
#include <cmath>

namespace needle::pbm {

namespace {

using Real = sunrealtype;

inline Real* data(N_Vector v) { return NV_DATA_S(v); }
inline sunindextype length(N_Vector v) { return NV_LENGTH_S(v); }

void linearSum(Real a, N_Vector x, Real b, N_Vector y, N_Vector z) {
  const Real *xd = data(x), *yd = data(y);
  Real* zd = data(z);
  for (sunindextype i = 0, n = length(x); i < n; ++i) zd[i] = a * xd[i] + b * yd[i];
}

void constant(Real c, N_Vector z) {
  Real* zd = data(z);
  for (sunindextype i = 0, n = length(z); i < n; ++i) zd[i] = c;
}

void product(N_Vector x, N_Vector y, N_Vector z) {
  const Real *xd = data(x), *yd = data(y);
  Real* zd = data(z);
  for (sunindextype i = 0, n = length(x); i < n; ++i) zd[i] = xd[i] * yd[i];
}

void quotient(N_Vector x, N_Vector y, N_Vector z) {
  const Real *xd = data(x), *yd = data(y);
  Real* zd = data(z);
  for (sunindextype i = 0, n = length(x); i < n; ++i) zd[i] = xd[i] / yd[i];
}

void scale(Real c, N_Vector x, N_Vector z) {
  const Real* xd = data(x);
  Real* zd = data(z);
  for (sunindextype i = 0, n = length(x); i < n; ++i) zd[i] = c * xd[i];
}

void absolute(N_Vector x, N_Vector z) {
  const Real* xd = data(x);
  Real* zd = data(z);
  for (sunindextype i = 0, n = length(x); i < n; ++i) zd[i] = std::abs(xd[i]);
}

void inverse(N_Vector x, N_Vector z) {
  const Real* xd = data(x);
  Real* zd = data(z);
  for (sunindextype i = 0, n = length(x); i < n; ++i) zd[i] = 1.0 / xd[i];
}

void addConstant(N_Vector x, Real b, N_Vector z) {
  const Real* xd = data(x);
  Real* zd = data(z);
  for (sunindextype i = 0, n = length(x); i < n; ++i) zd[i] = xd[i] + b;
}

Real dotProduct(N_Vector x, N_Vector y) {
  const Real *xd = data(x), *yd = data(y);
  Real s = 0;
  for (sunindextype i = 0, n = length(x); i < n; ++i) s += xd[i] * yd[i];
  return s;
}

Real maxNorm(N_Vector x) {
  const Real* xd = data(x);
  Real m = 0;
  for (sunindextype i = 0, n = length(x); i < n; ++i) m = std::max(m, std::abs(xd[i]));
  return m;
}

Real weightedSquareSum(N_Vector x, N_Vector w) {
  const Real *xd = data(x), *wd = data(w);
  Real s = 0;
  for (sunindextype i = 0, n = length(x); i < n; ++i) {
    const Real p = xd[i] * wd[i];
    s += p * p;
  }
  return s;
}

Real weightedRmsNorm(N_Vector x, N_Vector w) {
  return std::sqrt(weightedSquareSum(x, w) / static_cast<Real>(length(x)));
}

Real weightedSquareSumMask(N_Vector x, N_Vector w, N_Vector id) {
  const Real *xd = data(x), *wd = data(w), *idd = data(id);
  Real s = 0;
  for (sunindextype i = 0, n = length(x); i < n; ++i)
    if (idd[i] > 0) {
      const Real p = xd[i] * wd[i];
      s += p * p;
    }
  return s;
}

Real weightedRmsNormMask(N_Vector x, N_Vector w, N_Vector id) {
  return std::sqrt(weightedSquareSumMask(x, w, id) / static_cast<Real>(length(x)));
}

Real minimum(N_Vector x) {
  const Real* xd = data(x);
  Real m = xd[0];
  for (sunindextype i = 1, n = length(x); i < n; ++i) m = std::min(m, xd[i]);
  return m;
}

Real weightedL2Norm(N_Vector x, N_Vector w) { return std::sqrt(weightedSquareSum(x, w)); }

Real l1Norm(N_Vector x) {
  const Real* xd = data(x);
  Real s = 0;
  for (sunindextype i = 0, n = length(x); i < n; ++i) s += std::abs(xd[i]);
  return s;
}

void compare(Real c, N_Vector x, N_Vector z) {
  const Real* xd = data(x);
  Real* zd = data(z);
  for (sunindextype i = 0, n = length(x); i < n; ++i) zd[i] = std::abs(xd[i]) >= c ? 1.0 : 0.0;
}

sunbooleantype inverseTest(N_Vector x, N_Vector z) {
  const Real* xd = data(x);
  Real* zd = data(z);
  bool none_zero = true;
  for (sunindextype i = 0, n = length(x); i < n; ++i) {
    if (xd[i] == 0.0)
      none_zero = false;
    else
      zd[i] = 1.0 / xd[i];
  }
  return none_zero ? SUNTRUE : SUNFALSE;
}

// c_i = ±2: x_i c_i > 0 required; c_i = ±1: x_i c_i >= 0; m_i = 1 where violated.
sunbooleantype constraintMask(N_Vector c, N_Vector x, N_Vector m) {
  const Real *cd = data(c), *xd = data(x);
  Real* md = data(m);
  bool ok = true;
  for (sunindextype i = 0, n = length(x); i < n; ++i) {
    md[i] = 0.0;
    if (cd[i] == 0.0) continue;
    const Real xc = xd[i] * cd[i];
    if ((std::abs(cd[i]) > 1.5 && xc <= 0.0) || (std::abs(cd[i]) > 0.5 && xc < 0.0)) {
      md[i] = 1.0;
      ok = false;
    }
  }
  return ok ? SUNTRUE : SUNFALSE;
}

Real minQuotient(N_Vector num, N_Vector denom) {
  const Real *nd = data(num), *dd = data(denom);
  Real m = DBL_MAX;  // SUNDIALS' BIG_REAL: no nonzero denominator
  for (sunindextype i = 0, n = length(num); i < n; ++i)
    if (dd[i] != 0.0) m = std::min(m, nd[i] / dd[i]);
  return m;
}

// z = Σ_k c_k X_k, summed left to right for each element (z may be one of the X_k).
int linearCombination(int nvec, Real* c, N_Vector* X, N_Vector z) {
  Real* zd = data(z);
  const sunindextype n = length(z);
  for (sunindextype i = 0; i < n; ++i) {
    Real s = c[0] * data(X[0])[i];
    for (int k = 1; k < nvec; ++k) s += c[k] * data(X[k])[i];
    zd[i] = s;
  }
  return 0;
}

// Z_k = a_k x + Y_k.
int scaleAddMulti(int nvec, Real* a, N_Vector x, N_Vector* Y, N_Vector* Z) {
  const Real* xd = data(x);
  const sunindextype n = length(x);
  for (int k = 0; k < nvec; ++k) {
    const Real* yd = data(Y[k]);
    Real* zd = data(Z[k]);
    for (sunindextype i = 0; i < n; ++i) zd[i] = a[k] * xd[i] + yd[i];
  }
  return 0;
}

int dotProductMulti(int nvec, N_Vector x, N_Vector* Y, Real* d) {
  for (int k = 0; k < nvec; ++k) d[k] = dotProduct(x, Y[k]);
  return 0;
}

int linearSumArray(int nvec, Real a, N_Vector* X, Real b, N_Vector* Y, N_Vector* Z) {
  for (int k = 0; k < nvec; ++k) linearSum(a, X[k], b, Y[k], Z[k]);
  return 0;
}

int scaleArray(int nvec, Real* c, N_Vector* X, N_Vector* Z) {
  for (int k = 0; k < nvec; ++k) scale(c[k], X[k], Z[k]);
  return 0;
}

int constantArray(int nvec, Real c, N_Vector* Z) {
  for (int k = 0; k < nvec; ++k) constant(c, Z[k]);
  return 0;
}

int weightedRmsNormArray(int nvec, N_Vector* X, N_Vector* W, Real* nrm) {
  for (int k = 0; k < nvec; ++k) nrm[k] = weightedRmsNorm(X[k], W[k]);
  return 0;
}

int weightedRmsNormMaskArray(int nvec, N_Vector* X, N_Vector* W, N_Vector id, Real* nrm) {
  for (int k = 0; k < nvec; ++k) nrm[k] = weightedRmsNormMask(X[k], W[k], id);
  return 0;
}

// Z_jk = a_j X_k + Y_jk, for each of the nvec vectors X_k and nsum multipliers a_j.
int scaleAddMultiArray(int nvec, int nsum, Real* a, N_Vector* X, N_Vector** Y, N_Vector** Z) {
  for (int k = 0; k < nvec; ++k)
    for (int j = 0; j < nsum; ++j) linearSum(a[j], X[k], 1.0, Y[j][k], Z[j][k]);
  return 0;
}

// Z_k = Σ_j c_j X_jk.
int linearCombinationArray(int nvec, int nsum, Real* c, N_Vector** X, N_Vector* Z) {
  const sunindextype n = length(Z[0]);
  for (int k = 0; k < nvec; ++k) {
    Real* zd = data(Z[k]);
    for (sunindextype i = 0; i < n; ++i) {
      Real s = c[0] * data(X[0][k])[i];
      for (int j = 1; j < nsum; ++j) s += c[j] * data(X[j][k])[i];
      zd[i] = s;
    }
  }
  return 0;
}

}  // namespace

N_Vector useCompiledSerialOps(N_Vector v) {
  N_Vector_Ops o = v->ops;
  o->nvlinearsum = linearSum;
  o->nvconst = constant;
  o->nvprod = product;
  o->nvdiv = quotient;
  o->nvscale = scale;
  o->nvabs = absolute;
  o->nvinv = inverse;
  o->nvaddconst = addConstant;
  o->nvdotprod = dotProduct;
  o->nvmaxnorm = maxNorm;
  o->nvwrmsnorm = weightedRmsNorm;
  o->nvwrmsnormmask = weightedRmsNormMask;
  o->nvmin = minimum;
  o->nvwl2norm = weightedL2Norm;
  o->nvl1norm = l1Norm;
  o->nvcompare = compare;
  o->nvinvtest = inverseTest;
  o->nvconstrmask = constraintMask;
  o->nvminquotient = minQuotient;
  // Serial vectors are one rank: the local reductions are the reductions.
  o->nvdotprodlocal = dotProduct;
  o->nvmaxnormlocal = maxNorm;
  o->nvminlocal = minimum;
  o->nvl1normlocal = l1Norm;
  o->nvinvtestlocal = inverseTest;
  o->nvconstrmasklocal = constraintMask;
  o->nvminquotientlocal = minQuotient;
  o->nvwsqrsumlocal = weightedSquareSum;
  o->nvwsqrsummasklocal = weightedSquareSumMask;
  o->nvlinearcombination = linearCombination;
  o->nvscaleaddmulti = scaleAddMulti;
  o->nvdotprodmulti = dotProductMulti;
  o->nvlinearsumvectorarray = linearSumArray;
  o->nvscalevectorarray = scaleArray;
  o->nvconstvectorarray = constantArray;
  o->nvwrmsnormvectorarray = weightedRmsNormArray;
  o->nvwrmsnormmaskvectorarray = weightedRmsNormMaskArray;
  o->nvscaleaddmultivectorarray = scaleAddMultiArray;
  o->nvlinearcombinationvectorarray = linearCombinationArray;
  return v;
}

}  // namespace needle::pbm
