// The compiled serial vector operations against SUNDIALS' own nvector_serial on random vectors:
// every operation CVODE can call gives the same numbers (to round-off), including aliased
// outputs, masks, zeros and constraint violations.
#include <catch2/catch.hpp>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <functional>
#include <random>
#include <vector>

#include "pbm/solver/SerialVectorOps.hpp"

using needle::pbm::useCompiledSerialOps;

namespace {

struct Context {
  SUNContext ctx = nullptr;
  Context() { REQUIRE(SUNContext_Create(nullptr, &ctx) == 0); }
  ~Context() { SUNContext_Free(&ctx); }
};

// Pairs of vectors with equal contents: .ref uses nvector_serial, .ours the compiled ops.
struct Pair {
  N_Vector ref, ours;
  Pair(SUNContext ctx, const std::vector<double>& v) {
    ref = N_VNew_Serial(static_cast<sunindextype>(v.size()), ctx);
    N_VEnableFusedOps_Serial(ref, SUNTRUE);
    ours = useCompiledSerialOps(N_VClone(ref));
    std::copy(v.begin(), v.end(), NV_DATA_S(ref));
    std::copy(v.begin(), v.end(), NV_DATA_S(ours));
  }
  ~Pair() {
    N_VDestroy(ours);
    N_VDestroy(ref);
  }
  Pair(const Pair&) = delete;
  Pair& operator=(const Pair&) = delete;
};

void requireSame(const Pair& p) {
  const sunindextype n = NV_LENGTH_S(p.ref);
  for (sunindextype i = 0; i < n; ++i) REQUIRE(NV_DATA_S(p.ours)[i] == Approx(NV_DATA_S(p.ref)[i]).epsilon(1e-14).margin(1e-300));
}

std::vector<double> randomVector(std::mt19937& g, std::size_t n, double zero_share = 0.0) {
  std::uniform_real_distribution<double> u(-2.0, 3.0), s(0.0, 1.0);
  std::vector<double> v(n);
  for (double& x : v) x = s(g) < zero_share ? 0.0 : u(g);
  return v;
}

}  // namespace

TEST_CASE("compiled serial vector operations equal nvector_serial's", "[pbm][nvector]") {
  Context c;
  std::mt19937 g(7);
  const std::size_t n = 37;
  Pair x(c.ctx, randomVector(g, n, 0.2)), y(c.ctx, randomVector(g, n)), z(c.ctx, randomVector(g, n));
  Pair w(c.ctx, randomVector(g, n)), id(c.ctx, randomVector(g, n, 0.3));
  // Clones carry the compiled table, as CVODE's internal vectors must.
  N_Vector clone = N_VClone(x.ours);
  REQUIRE(clone->ops->nvwrmsnorm == x.ours->ops->nvwrmsnorm);
  REQUIRE(clone->ops->nvwrmsnorm != x.ref->ops->nvwrmsnorm);
  N_VDestroy(clone);

  using Op = std::function<void(N_Vector, N_Vector, N_Vector, N_Vector)>;  // (x, y, z, w) -> z
  const std::vector<std::pair<const char*, Op>> elementwise = {
      {"LinearSum", [](N_Vector a, N_Vector b, N_Vector r, N_Vector) { N_VLinearSum(0.7, a, -1.3, b, r); }},
      {"LinearSum in place", [](N_Vector a, N_Vector b, N_Vector, N_Vector) { N_VLinearSum(0.7, a, -1.3, b, a); }},
      {"Const", [](N_Vector, N_Vector, N_Vector r, N_Vector) { N_VConst(4.25, r); }},
      {"Prod", [](N_Vector a, N_Vector b, N_Vector r, N_Vector) { N_VProd(a, b, r); }},
      {"Div", [](N_Vector a, N_Vector b, N_Vector r, N_Vector) { N_VDiv(a, b, r); }},
      {"Scale", [](N_Vector a, N_Vector, N_Vector r, N_Vector) { N_VScale(-2.5, a, r); }},
      {"Abs", [](N_Vector a, N_Vector, N_Vector r, N_Vector) { N_VAbs(a, r); }},
      {"Inv", [](N_Vector, N_Vector b, N_Vector r, N_Vector) { N_VInv(b, r); }},
      {"AddConst", [](N_Vector a, N_Vector, N_Vector r, N_Vector) { N_VAddConst(a, 0.125, r); }},
      {"Compare", [](N_Vector a, N_Vector, N_Vector r, N_Vector) { N_VCompare(1.0, a, r); }},
  };
  for (const auto& [name, op] : elementwise) {
    INFO(name);
    Pair xa(c.ctx, std::vector<double>(NV_DATA_S(x.ref), NV_DATA_S(x.ref) + n));
    op(xa.ref, y.ref, z.ref, w.ref);
    op(xa.ours, y.ours, z.ours, w.ours);
    requireSame(z);
    requireSame(xa);
  }

  SECTION("reductions") {
    CHECK(N_VDotProd(x.ours, y.ours) == Approx(N_VDotProd(x.ref, y.ref)).epsilon(1e-14));
    CHECK(N_VMaxNorm(x.ours) == N_VMaxNorm(x.ref));
    CHECK(N_VWrmsNorm(x.ours, w.ours) == Approx(N_VWrmsNorm(x.ref, w.ref)).epsilon(1e-14));
    CHECK(N_VWrmsNormMask(x.ours, w.ours, id.ours) == Approx(N_VWrmsNormMask(x.ref, w.ref, id.ref)).epsilon(1e-14));
    CHECK(N_VMin(x.ours) == N_VMin(x.ref));
    CHECK(N_VWL2Norm(x.ours, w.ours) == Approx(N_VWL2Norm(x.ref, w.ref)).epsilon(1e-14));
    CHECK(N_VL1Norm(x.ours) == Approx(N_VL1Norm(x.ref)).epsilon(1e-14));
    CHECK(N_VMinQuotient(y.ours, x.ours) == N_VMinQuotient(y.ref, x.ref));
    CHECK(N_VWSqrSumLocal(x.ours, w.ours) == Approx(N_VWSqrSumLocal(x.ref, w.ref)).epsilon(1e-14));
    CHECK(N_VWSqrSumMaskLocal(x.ours, w.ours, id.ours) ==
          Approx(N_VWSqrSumMaskLocal(x.ref, w.ref, id.ref)).epsilon(1e-14));
    Pair zeros(c.ctx, std::vector<double>(n, 0.0));
    CHECK(N_VMinQuotient(y.ours, zeros.ours) == N_VMinQuotient(y.ref, zeros.ref));  // BIG_REAL
  }

  SECTION("inverse test: zeros are reported and left alone") {
    CHECK(N_VInvTest(x.ours, z.ours) == N_VInvTest(x.ref, z.ref));
    CHECK(N_VInvTest(x.ours, z.ours) == SUNFALSE);  // x has zeros
    requireSame(z);
    CHECK(N_VInvTest(y.ours, z.ours) == SUNTRUE);
  }

  SECTION("constraint mask: > 0, >= 0, < 0, <= 0 and none") {
    std::vector<double> cv(n);
    const double kinds[] = {2.0, 1.0, -1.0, -2.0, 0.0};
    for (std::size_t i = 0; i < n; ++i) cv[i] = kinds[i % 5];
    Pair cons(c.ctx, cv);
    const auto ok_ref = N_VConstrMask(cons.ref, x.ref, z.ref);
    CHECK(N_VConstrMask(cons.ours, x.ours, z.ours) == ok_ref);
    CHECK(ok_ref == SUNFALSE);  // random signs violate some
    requireSame(z);
    Pair positive(c.ctx, std::vector<double>(n, 1.0));
    CHECK(N_VConstrMask(cons.ours, positive.ours, z.ours) == SUNFALSE);  // the <= 0 and < 0 ones
    std::vector<double> ones(n, 1.0);
    Pair relaxed(c.ctx, ones);
    CHECK(N_VConstrMask(relaxed.ours, positive.ours, z.ours) == SUNTRUE);
  }

  SECTION("fused and array operations, with the output aliasing the first input") {
    double coef[3] = {1.0, -0.5, 2.0};
    N_Vector Xr[3] = {z.ref, x.ref, y.ref}, Xo[3] = {z.ours, x.ours, y.ours};
    REQUIRE(N_VLinearCombination(3, coef, Xr, z.ref) == 0);
    REQUIRE(N_VLinearCombination(3, coef, Xo, z.ours) == 0);
    requireSame(z);
    coef[0] = 0.3;
    REQUIRE(N_VLinearCombination(3, coef, Xr, z.ref) == 0);
    REQUIRE(N_VLinearCombination(3, coef, Xo, z.ours) == 0);
    requireSame(z);

    Pair a(c.ctx, randomVector(g, n)), b(c.ctx, randomVector(g, n));
    N_Vector Yr[2] = {a.ref, b.ref}, Yo[2] = {a.ours, b.ours};
    double s[2] = {1.5, -0.25};
    REQUIRE(N_VScaleAddMulti(2, s, x.ref, Yr, Yr) == 0);
    REQUIRE(N_VScaleAddMulti(2, s, x.ours, Yo, Yo) == 0);
    requireSame(a);
    requireSame(b);

    REQUIRE(N_VScaleVectorArray(2, s, Yr, Yr) == 0);
    REQUIRE(N_VScaleVectorArray(2, s, Yo, Yo) == 0);
    requireSame(a);
    requireSame(b);

    N_Vector Wr[2] = {w.ref, y.ref}, Wo[2] = {w.ours, y.ours};
    REQUIRE(N_VLinearSumVectorArray(2, 0.5, Yr, -2.0, Wr, Yr) == 0);
    REQUIRE(N_VLinearSumVectorArray(2, 0.5, Yo, -2.0, Wo, Yo) == 0);
    requireSame(a);
    requireSame(b);

    double nr[2], no[2];
    REQUIRE(N_VWrmsNormVectorArray(2, Yr, Wr, nr) == 0);
    REQUIRE(N_VWrmsNormVectorArray(2, Yo, Wo, no) == 0);
    CHECK(no[0] == Approx(nr[0]).epsilon(1e-14));
    CHECK(no[1] == Approx(nr[1]).epsilon(1e-14));
    REQUIRE(N_VWrmsNormMaskVectorArray(2, Yr, Wr, id.ref, nr) == 0);
    REQUIRE(N_VWrmsNormMaskVectorArray(2, Yo, Wo, id.ours, no) == 0);
    CHECK(no[0] == Approx(nr[0]).epsilon(1e-14));
    CHECK(no[1] == Approx(nr[1]).epsilon(1e-14));

    REQUIRE(N_VDotProdMulti(2, x.ref, Yr, nr) == 0);
    REQUIRE(N_VDotProdMulti(2, x.ours, Yo, no) == 0);
    CHECK(no[0] == Approx(nr[0]).epsilon(1e-13));
    CHECK(no[1] == Approx(nr[1]).epsilon(1e-13));

    // Z_j = a_j X + Y_j for a one-vector array; and Z = Σ_j c_j X_j for one vector.
    N_Vector Xa_r[1] = {x.ref}, Xa_o[1] = {x.ours};
    N_Vector* YYr[2] = {&Yr[0], &Yr[1]};
    N_Vector* YYo[2] = {&Yo[0], &Yo[1]};
    REQUIRE(N_VScaleAddMultiVectorArray(1, 2, s, Xa_r, YYr, YYr) == 0);
    REQUIRE(N_VScaleAddMultiVectorArray(1, 2, s, Xa_o, YYo, YYo) == 0);
    requireSame(a);
    requireSame(b);
    N_Vector* XXr[2] = {&Yr[0], &Yr[1]};
    N_Vector* XXo[2] = {&Yo[0], &Yo[1]};
    N_Vector Zr[1] = {z.ref}, Zo[1] = {z.ours};
    REQUIRE(N_VLinearCombinationVectorArray(1, 2, s, XXr, Zr) == 0);
    REQUIRE(N_VLinearCombinationVectorArray(1, 2, s, XXo, Zo) == 0);
    requireSame(z);

    REQUIRE(N_VConstVectorArray(2, -3.0, Yr) == 0);
    REQUIRE(N_VConstVectorArray(2, -3.0, Yo) == 0);
    requireSame(a);
    requireSame(b);
  }
}
