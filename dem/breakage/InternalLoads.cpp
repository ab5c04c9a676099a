// See InternalLoads.hpp.
#include "dem/breakage/InternalLoads.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace needle::dem {

int breakagePlaneCount(double R, double h, double spacing) {
  const double range = h - R;  // |s| <= h − R keeps both tip-to-cut lengths >= 2R
  if (range < 0 || !(spacing > 0)) return 0;
  return static_cast<int>(std::floor(2 * range / spacing + 1e-9)) + 1;
}

void breakagePlanes(double R, double h, double spacing, std::vector<double>& s) {
  s.clear();
  const int n = breakagePlaneCount(R, h, spacing);
  for (int k = 0; k < n; ++k) s.push_back((k - 0.5 * (n - 1)) * spacing);
}

PlaneSegments planeSegments(double R, double h, double spacing) {
  const int n = breakagePlaneCount(R, h, spacing);
  return PlaneSegments::of(-0.5 * (n - 1) * spacing, spacing, n, R);
}

std::vector<double> breakagePlanes(double R, double h, double spacing) {
  std::vector<double> s;
  breakagePlanes(R, h, spacing, s);
  return s;
}

namespace {
// I ω for an axisymmetric inertia about an axis a.
Vec3 apply(double Ia, double It, const Vec3& a, const Vec3& w) { return It * w + (Ia - It) * dot(a, w) * a; }
Vec3 solve(double Ia, double It, const Vec3& a, const Vec3& t) { return (1.0 / It) * t + (1.0 / Ia - 1.0 / It) * dot(a, t) * a; }

// The particle's motion from its contacts and weight (the same forces its pieces see), and the
// terms every plane shares, seen from the side the pieces lie on (a = ±axis).
struct SideFrame {
  Vec3 a, u, w, alpha, p2, au, aw;
  double sign, mass;  // a = sign·axis
};

// From the resultant force and moment (about the centre) of the particle's contacts.
SideFrame sideFrame(const RigidState& st, const Vec3& F_contacts, const Vec3& T_contacts, bool minus_side) {
  const double R = st.radius, h = st.half, rho = st.density, pi = std::numbers::pi;
  const double l = 2 * h, mc = rho * pi * R * R * l, m_cap = rho * 2.0 / 3.0 * pi * R * R * R, m = mc + 2 * m_cap;
  const double Ia = mc * R * R / 2 + 2 * m_cap * 2.0 / 5.0 * R * R;
  const double It = mc * (l * l / 12 + R * R / 4) + 2 * m_cap * (2 * R * R / 5 + l * l / 4 + 3 * l * R / 8);
  const Vec3 F_all = m * st.gravity + F_contacts;
  SideFrame f;
  f.mass = m;
  const Vec3 acc = (1.0 / m) * F_all;
  f.alpha = solve(Ia, It, st.axis, T_contacts - cross(st.omega, apply(Ia, It, st.axis, st.omega)));
  f.sign = minus_side ? -1.0 : 1.0;
  f.a = f.sign * st.axis;  // the piece lies beyond the plane along a
  // A body point at ζ a from the centre accelerates as acc + ζ w; u is the acceleration less g.
  f.u = acc - st.gravity;
  f.w = cross(f.alpha, f.a) + cross(st.omega, cross(st.omega, f.a));
  // I_P α + ω × I_P ω for an axisymmetric inertia (J transverse, Ia axial) = J α + (Ia − J) p2.
  f.p2 = dot(f.a, f.alpha) * f.a + dot(f.a, st.omega) * cross(st.omega, f.a);
  f.au = cross(f.a, f.u);
  f.aw = cross(f.a, f.w);
  return f;
}

SideFrame sideFrame(const RigidState& st, std::span<const AxialContact> contacts, bool minus_side) {
  Vec3 F, T;
  for (const auto& c : contacts) {
    F += c.force;
    T += cross(c.point - st.centre, c.force);
  }
  return sideFrame(st, F, T, minus_side);
}

// Section constants of Eqs. 3–4 for a circle of radius R, as multipliers.
struct Section {
  double per_area, bending, shear, torsion;  // 1/A, R/I, 4/(3A), R/I_p
  explicit Section(double R)
      : per_area(1 / (std::numbers::pi * R * R)), bending(4 / (std::numbers::pi * R * R * R)),
        shear(4 / (3 * std::numbers::pi * R * R)), torsion(2 / (std::numbers::pi * R * R * R)) {}
};

// The particle's motion, as the norms the load bounds below use: its mass m, |u|, |w|, |α|, |p2|,
// |a×u| and |a×w| of the balance below (LoadPolynomials). On scalar components, so that mayBreak's
// vectorised loop can inline it (OpenMP simd lanes cannot hold structs): the capsule's radius
// R, core half-length h and density ρ, its axis a and angular velocity ω, and its contacts'
// resultant force F_c and moment T_c about the centre. The motion is that of sideFrame, with
// u = F_c/m (the acceleration less gravity).
[[gnu::always_inline]] inline void motionTerms(double R, double h, double rho, double ax, double ay, double az, double wx,
                                               double wy, double wz, double Fx, double Fy, double Fz, double Tx, double Ty,
                                               double Tz, double& m, double& u, double& w, double& alpha, double& p2,
                                               double& au, double& aw) {
  const double pi = std::numbers::pi;
  // Mass and inertia of the capsule (as sideFrame).
  const double l = 2 * h, mc = rho * pi * R * R * l, m_cap = rho * 2.0 / 3.0 * pi * R * R * R;
  m = mc + 2 * m_cap;
  const double Ia = mc * R * R / 2 + 2 * m_cap * 2.0 / 5.0 * R * R;
  const double It = mc * (l * l / 12 + R * R / 4) + 2 * m_cap * (2 * R * R / 5 + l * l / 4 + 3 * l * R / 8);
  const double ux = Fx / m, uy = Fy / m, uz = Fz / m;
  // α = I⁻¹ (T − ω × I ω), I ω = It ω + (Ia − It)(a·ω) a
  const double aw_dot = ax * wx + ay * wy + az * wz;
  const double Iwx = It * wx + (Ia - It) * aw_dot * ax, Iwy = It * wy + (Ia - It) * aw_dot * ay,
               Iwz = It * wz + (Ia - It) * aw_dot * az;
  const double qx = Tx - (wy * Iwz - wz * Iwy), qy = Ty - (wz * Iwx - wx * Iwz), qz = Tz - (wx * Iwy - wy * Iwx);
  const double aq = ax * qx + ay * qy + az * qz, k = 1.0 / Ia - 1.0 / It;
  const double alx = qx / It + k * aq * ax, aly = qy / It + k * aq * ay, alz = qz / It + k * aq * az;
  // w = α × a + ω × (ω × a), p2 = (a·α) a + (a·ω)(ω × a)
  const double oax = wy * az - wz * ay, oay = wz * ax - wx * az, oaz = wx * ay - wy * ax;
  const double w_x = (aly * az - alz * ay) + (wy * oaz - wz * oay), w_y = (alz * ax - alx * az) + (wz * oax - wx * oaz),
               w_z = (alx * ay - aly * ax) + (wx * oay - wy * oax);
  const double a_al = ax * alx + ay * aly + az * alz;
  const double p2x = a_al * ax + aw_dot * oax, p2y = a_al * ay + aw_dot * oay, p2z = a_al * az + aw_dot * oaz;
  const double aux = ay * uz - az * uy, auy = az * ux - ax * uz, auz = ax * uy - ay * ux;
  const double awx = ay * w_z - az * w_y, awy = az * w_x - ax * w_z, awz = ax * w_y - ay * w_x;
  auto len = [](double x, double y, double z) { return std::sqrt(x * x + y * y + z * z); };
  u = len(ux, uy, uz), w = len(w_x, w_y, w_z), alpha = len(alx, aly, alz), p2 = len(p2x, p2y, p2z);
  au = len(aux, auy, auz), aw = len(awx, awy, awz);
}

// |F_int| ≤ Fb: the mean of the two pieces' bounds (firstBoundHolds).
[[gnu::always_inline]] inline double forceBound(double m, double u, double w, double h, double R, double F_sum) {
  return 0.5 * (m * u + m * (h + R) * w + F_sum);
}

// Eqs. 3–4 with |F_int| ≤ Fb for both N and V, and |M_int| ≤ Mb for both bending and torsion.
[[gnu::always_inline]] inline bool stressesWithin(double R, double Fb, double Mb, double tensile, double shear) {
  const double pi = std::numbers::pi;
  // Section constants (Section): 1/A, R/I, 4/(3A), R/I_p.
  const double per_area = 1 / (pi * R * R), bending = 4 / (pi * R * R * R), shear_area = 4 / (3 * pi * R * R),
               torsion = 2 / (pi * R * R * R);
  return Fb * per_area + Mb * bending <= tensile && Fb * shear_area + Mb * torsion <= shear;
}

// A bound on the loads at any plane from the terms of the balance below. The loads are those
// of either piece, so |F_int| is at most the mean of the two pieces' bounds, and |M_int| at
// most the inertial terms of the largest piece plus a bound on the contacts' moment about the
// plane, `contact_moment`, taken from either side:
//   |F_int| ≤ ½ [m|u| + m(h+R)|w| + Σ|F_c|]
//   |M_int| ≤ J|α| + max(Ia, J)|p2| + ½ m L (|a×u| + h|a×w|) + contact_moment
// (J, Ia of the largest piece, which bounds each piece). True when neither strength can be
// reached. (mayBreak's bound takes the inertial terms segment by segment instead: pieceMoment.)
[[gnu::always_inline]] inline bool firstBoundHolds(double R, double h, double rho, double ax, double ay, double az, double wx, double wy,
                            double wz, double Fx, double Fy, double Fz, double Tx, double Ty, double Tz, double F_sum,
                            double contact_moment, double tensile, double shear) {
  double m, u, w, alpha, p2, au, aw;
  motionTerms(R, h, rho, ax, ay, az, wx, wy, wz, Fx, Fy, Fz, Tx, Ty, Tz, m, u, w, alpha, p2, au, aw);
  // The largest piece (pieceBeyond(−h)).
  const Piece big = pieceBeyond(R, h, rho, -h);
  const double L = 2 * (h + R);
  const double Fb = forceBound(m, u, w, h, R, F_sum);
  const double Mb = big.I_plane * alpha + std::max(big.I_axial, big.I_plane) * p2 + 0.5 * m * L * (au + h * aw) + contact_moment;
  return stressesWithin(R, Fb, Mb, tensile, shear);
}

// The balance of the piece beyond s (Newton; Euler about the plane centre P = s a, a body
// point — e.g. Meriam & Kraige, Dynamics §7):
//   F_int = m u + (Q + m s) w − F_c                       (m ζ_cm = Q + m s about the centre)
//   M_int = J α + (Ia − J) p2 + Q (a×u + s a×w) − T_c + s a × F_c
// with the piece's m, Q, Ia, J of pieceBeyond. Those are polynomials in s (lc = h − s), so the
// inertial terms are F(s) = f0 + f1 s + f2 s² and M(s) = g0 + … + g3 s³, and a plane costs
// two Horner evaluations; F_c and T_c change only where a sweep passes a contact.
struct LoadPolynomials {
  Vec3 f0, f1, f2, g0, g1, g2, g3;
};

LoadPolynomials loadPolynomials(const RigidState& st, const SideFrame& f) {
  const double R = st.radius, h = st.half, rho = st.density, pi = std::numbers::pi;
  const double Ac = rho * pi * R * R, mh = rho * 2.0 / 3.0 * pi * R * R * R;  // cylinder mass per length, a cap
  const double m0 = Ac * h + mh;                                               // m = m0 − Ac s
  const double Q0 = Ac * h * h / 2 + mh * h + 3.0 / 8.0 * R * mh, Q1 = -m0, Q2 = Ac / 2;  // Q = Q0 + Q1 s + Q2 s²
  const double ia0 = Ac * h * R * R / 2 + 2.0 / 5.0 * mh * R * R, ia1 = -Ac * R * R / 2;
  const double j0 = Ac * h * h * h / 3 + Ac * R * R * h / 4 + mh * (2.0 / 5.0 * R * R + h * h + 3.0 / 4.0 * R * h);
  const double j1 = -Ac * h * h - Ac * R * R / 4 - mh * (2 * h + 3.0 / 4.0 * R), j2 = m0, j3 = -Ac / 3;
  LoadPolynomials P;
  P.f0 = m0 * f.u + Q0 * f.w;  // Q + m s = Q0 − Ac s²/2
  P.f1 = -Ac * f.u;
  P.f2 = -0.5 * Ac * f.w;
  const Vec3 ap = f.alpha - f.p2;
  P.g0 = j0 * f.alpha + (ia0 - j0) * f.p2 + Q0 * f.au;
  P.g1 = j1 * f.alpha + (ia1 - j1) * f.p2 + Q1 * f.au + Q0 * f.aw;
  P.g2 = j2 * ap + Q2 * f.au + Q1 * f.aw;
  P.g3 = j3 * ap + Q2 * f.aw;
  return P;
}

// Contacts by their coordinate along a, farthest first: the piece beyond each plane, visited
// from the far tip inwards, gains the contacts that pass its plane.
void orderAlong(const RigidState& st, const Vec3& a, std::span<const AxialContact> contacts,
                std::vector<std::pair<double, std::uint32_t>>& order) {
  // Insertion sort: a particle has a handful of contacts, and this runs for many particles a step.
  order.resize(contacts.size());
  for (std::uint32_t k = 0; k < contacts.size(); ++k) {
    const std::pair<double, std::uint32_t> e{dot(contacts[k].point - st.centre, a), k};
    std::size_t j = k;
    for (; j > 0 && order[j - 1].first < e.first; --j) order[j] = order[j - 1];
    order[j] = e;
  }
}

// The constant and linear terms of F_int and M_int with the contacts passed so far.
struct SweepTerms {
  Vec3 F0, M0, M1;
  void pass(const RigidState& st, const Vec3& a, const AxialContact& c) {
    F0 -= c.force;
    M0 -= cross(c.point - st.centre, c.force);
    M1 += cross(a, c.force);
  }
};

// The loads at each plane, handed to `use(k, F_int, M_int)`: the one place the Newton–Euler
// balance of a piece is evaluated. `order` from orderAlong.
template <class Use>
void forEachPlane(const RigidState& st, const SideFrame& f, const LoadPolynomials& P,
                  std::span<const AxialContact> contacts, std::span<const double> planes,
                  const std::vector<std::pair<double, std::uint32_t>>& order, Use&& use) {
  const double sgn = f.sign;
  std::size_t next = 0;
  SweepTerms t{P.f0, P.g0, P.g1};
  const std::size_t n = planes.size();
  for (std::size_t visit = 0; visit < n; ++visit) {
    const std::size_t k = sgn < 0 ? visit : n - 1 - visit;  // s = sgn·planes[k] decreasing
    const double s = sgn * planes[k];  // in the piece's own axial coordinate
    for (; next < order.size() && order[next].first > s; ++next) t.pass(st, f.a, contacts[order[next].second]);
    const Vec3 F_int = t.F0 + s * (P.f1 + s * P.f2);
    const Vec3 M_int = t.M0 + s * (t.M1 + s * (P.g2 + s * P.g3));
    use(k, F_int, M_int);
  }
}

}  // namespace

void internalLoads(const RigidState& st, std::span<const AxialContact> contacts, std::span<const double> planes,
                   bool minus_side, std::span<PlaneLoad> out, std::vector<std::pair<double, std::uint32_t>>& order) {
  const Section sec(st.radius);
  const SideFrame f = sideFrame(st, contacts, minus_side);
  const Vec3& a = f.a;
  orderAlong(st, a, contacts, order);
  forEachPlane(st, f, loadPolynomials(st, f), contacts, planes, order, [&](std::size_t k, const Vec3& F, const Vec3& M) {
    PlaneLoad& L = out[k];
    L.s = planes[k];
    L.force = F;
    L.moment = M;
    const double along = dot(F, a);
    L.N = -along;  // the − piece pulling the + piece back is tension
    L.V = norm(F - along * a);
    L.T = std::abs(dot(M, a));
    L.M = norm(M - dot(M, a) * a);
    L.sigma = L.N * sec.per_area + L.M * sec.bending;
    L.tau = L.V * sec.shear + L.T * sec.torsion;
  });
}

StrongestPlane strongestPlane(const RigidState& st, std::span<const AxialContact> contacts, std::span<const double> planes,
                              double tensile, double shear, BreakTestWork& work, const ContactResultant* resultant) {
  const Section sec(st.radius);
  StrongestPlane best;
  if (planes.empty()) return best;
  const Vec3& a = st.axis;  // the pieces beyond the planes lie along +axis
  const std::size_t n = planes.size();
  // The contacts by the planes they lie beyond: bucket b holds those with s_{b−1} < z ≤ s_b
  // (b = the number of planes below z), as force and moment about the centre. The piece beyond
  // plane k holds buckets k+1 … n, so the loads of forEachPlane follow from sums over buckets,
  // with no sorting. In the same pass, the resultants and the per-contact first bound:
  // Σ|F_c| |z_c − s| is convex in s, so over the planes it is largest at the first or the last.
  work.buckets.assign(2 * (n + 1), Vec3{});
  Vec3* Fb = work.buckets.data();
  Vec3* Tb = Fb + (n + 1);
  const double s_lo = planes.front(), s_hi = planes.back();
  const double per_gap = n > 1 ? (n - 1) / (s_hi - s_lo) : 0.0;  // planes are near-uniform: a first guess
  double F_sum = 0, lever_lo = 0, lever_hi = 0;
  Vec3 F_c, T_c;
  for (const auto& c : contacts) {
    const Vec3 r = c.point - st.centre;
    const double fc = norm(c.force), z = dot(r, a);
    F_c += c.force;
    T_c += cross(r, c.force);
    F_sum += fc;
    lever_lo += fc * std::abs(z - s_lo);
    lever_hi += fc * std::abs(z - s_hi);
    const double guess = std::ceil((z - s_lo) * per_gap);
    std::size_t b = guess <= 0 ? 0 : guess >= static_cast<double>(n) ? n : static_cast<std::size_t>(guess);
    while (b > 0 && !(planes[b - 1] < z)) --b;  // exact: the guess is off only by rounding
    while (b < n && planes[b] < z) ++b;
    Fb[b] += c.force;
    Tb[b] += cross(r, c.force);
  }
  if (resultant) F_c = resultant->force, T_c = resultant->moment;
  // The contacts' moment about any plane is at most the mean over the two pieces of
  // Σ|F_c| (|z_c − s| + R). Particles near breaking get here past mayBreak; a few end here.
  const double contact_moment = 0.5 * (std::max(lever_lo, lever_hi) + st.radius * F_sum);
  if (firstBoundHolds(st.radius, st.half, st.density, a.x, a.y, a.z, st.omega.x, st.omega.y, st.omega.z, F_c.x, F_c.y,
                      F_c.z, T_c.x, T_c.y, T_c.z, F_sum, contact_moment, tensile, shear)) {
    best.bounded = true;
    return best;
  }
  const SideFrame f = sideFrame(st, F_c, T_c, false);
  // The constant and linear terms at each plane, from the far tip inwards (SweepTerms), as
  // columns, so that the stresses of all planes are formed in one vectorised loop.
  const LoadPolynomials P = loadPolynomials(st, f);
  // The columns run to a whole number of 8-wide vectors (the planes beyond n repeat the last),
  // so that no plane is left to a scalar remainder.
  const std::size_t m = (n + 7) / 8 * 8;
  work.columns.resize(13 * m);
  double* col = work.columns.data();
  double *F0x = col, *F0y = col + m, *F0z = col + 2 * m, *M0x = col + 3 * m, *M0y = col + 4 * m, *M0z = col + 5 * m;
  double *M1x = col + 6 * m, *M1y = col + 7 * m, *M1z = col + 8 * m, *sig = col + 9 * m, *ta = col + 10 * m,
         *ratio = col + 11 * m, *S = col + 12 * m;
  SweepTerms t{P.f0, P.g0, P.g1};
  for (std::size_t k = n; k-- > 0;) {
    t.F0 -= Fb[k + 1];
    t.M0 -= Tb[k + 1];
    t.M1 += cross(a, Fb[k + 1]);
    F0x[k] = t.F0.x, F0y[k] = t.F0.y, F0z[k] = t.F0.z;
    M0x[k] = t.M0.x, M0y[k] = t.M0.y, M0z[k] = t.M0.z;
    M1x[k] = t.M1.x, M1y[k] = t.M1.y, M1z[k] = t.M1.z;
    S[k] = planes[k];
  }
  for (std::size_t k = n; k < m; ++k)
    for (double* c : {F0x, F0y, F0z, M0x, M0y, M0z, M1x, M1y, M1z, S}) c[k] = c[n - 1];
  // On scalars with ternaries (std::max takes references: GCC would keep per-lane copies).
#pragma omp simd
  for (std::size_t k = 0; k < m; ++k) {
    // F = F0 + s (f1 + s f2), M = M0 + s (M1 + s (g2 + s g3)) as in forEachPlane.
    const double s = S[k];
    const double Fx = F0x[k] + s * (P.f1.x + s * P.f2.x), Fy = F0y[k] + s * (P.f1.y + s * P.f2.y),
                 Fz = F0z[k] + s * (P.f1.z + s * P.f2.z);
    const double Mx = M0x[k] + s * (M1x[k] + s * (P.g2.x + s * P.g3.x)),
                 My = M0y[k] + s * (M1y[k] + s * (P.g2.y + s * P.g3.y)),
                 Mz = M0z[k] + s * (M1z[k] + s * (P.g2.z + s * P.g3.z));
    const double N = -(Fx * a.x + Fy * a.y + Fz * a.z), T = Mx * a.x + My * a.y + Mz * a.z;
    const double v2 = (Fx * Fx + Fy * Fy + Fz * Fz) - N * N, mb2 = (Mx * Mx + My * My + Mz * Mz) - T * T;
    const double V2 = 0.0 < v2 ? v2 : 0.0, Mb2 = 0.0 < mb2 ? mb2 : 0.0;  // as std::max(0.0, x)
    const double sk = N * sec.per_area + std::sqrt(Mb2) * sec.bending, tk = std::sqrt(V2) * sec.shear + std::abs(T) * sec.torsion;
    const double rs = sk / tensile, rt = tk / shear;
    sig[k] = sk, ta[k] = tk, ratio[k] = rs < rt ? rt : rs;  // as std::max(rs, rt)
  }
  for (std::size_t k = n; k-- > 0;) {  // from the far tip inwards: a tie goes to the plane met first
    if (ratio[k] > best.ratio) best.ratio = ratio[k], best.plane = static_cast<int>(k);
    const bool over = ratio[k] > 1.0;
    best.planes_over += over;
    best.places_over += over && (k + 1 == n || !(ratio[k + 1] > 1.0));
  }
  if (best.plane >= 0) {
    best.sigma = sig[best.plane];
    best.tau = ta[best.plane];
    best.mode = best.sigma / tensile >= best.tau / shear ? 1 : 2;
  }
  return best;
}

namespace {
// max(|T − lo (a × F)|, |T − hi (a × F)|): the norm of an affine function of s is convex, so
// over the planes lo … hi of a segment it is largest at the first or the last.
[[gnu::always_inline]] inline double affineMax(double ax, double ay, double az, double Fx, double Fy, double Fz, double Tx,
                                               double Ty, double Tz, double lo, double hi) {
  const double bx = ay * Fz - az * Fy, by = az * Fx - ax * Fz, bz = ax * Fy - ay * Fx;
  const double lx = Tx - lo * bx, ly = Ty - lo * by, lz = Tz - lo * bz, hx = Tx - hi * bx, hy = Ty - hi * by, hz = Tz - hi * bz;
  const double l2 = lx * lx + ly * ly + lz * lz, h2 = hx * hx + hy * hy + hz * hz;
  return std::sqrt(l2 > h2 ? l2 : h2);
}

// The bound on |M_int| at any plane, contacts and inertia, from the sums by segment g
// (PlaneSegments::add) and the motion's norms, and a bound on Σ|F_c| (`F_sum`). The contacts'
// moment about a plane s of segment k, from the + side:
//   |Σ_{z_c > s} (r_c − s a) × F_c| ≤ |T_{>k} − s a × F_{>k}| + Σ_{c in k} |F_c| (max(z_c − lo_k, 0) + R)
// with F_{>k}, T_{>k} the resultants of the segments beyond k (all their contacts lie beyond
// every plane of k) and lo_k its first plane (|r_c − s a| ≤ |z_c − s| + R); from the − side the
// same with the segments before k and the last plane hi_k. Each side adds its piece's inertial
// terms (pieceMoment). M_int is the same from either side, so the smaller holds; the bound is
// the largest over the segments. For Σ|F_c|: each contact's
// two terms add up to at least |F_c| (hi_k − lo_k + 2R).
//
// Segment k, given the resultants of the segments before it (b…) and of all (t…), and the
// inertial terms' bound of each side's piece (pieceMoment).
[[gnu::always_inline]] inline double segmentSide(const double* c, double bx, double by, double bz, double btx, double bty,
                                                 double btz, double tx, double ty, double tz, double ttx, double tty,
                                                 double ttz, double lo, double hi, double ax, double ay, double az,
                                                 double inertia_plus, double inertia_minus) {
  const double plus = affineMax(ax, ay, az, tx - bx - c[0], ty - by - c[1], tz - bz - c[2], ttx - btx - c[3], tty - bty - c[4],
                                ttz - btz - c[5], lo, hi) + c[6] + inertia_plus;
  const double minus = affineMax(ax, ay, az, bx, by, bz, btx, bty, btz, lo, hi) + c[7] + inertia_minus;
  return plus < minus ? plus : minus;
}

// The inertial terms' moment at the planes s in [lo, hi] of a segment, on the piece beyond them
// (the + side; the − side is the same in the frame a → −a, s → −s), from the balance below
// LoadPolynomials (M_int = J α + (Ia − J) p2 + Q (a×u + s a×w) − contacts):
//   ≤ J|α| + max(Ia, J)|p2| + Q (|a×u| + max(|lo|, |hi|)|a×w|)
// with J, Ia, Q of the piece beyond lo, the largest over the segment (all three shrink as s
// grows: pieceBeyond). The whole particle's (firstBoundHolds) is up to 8× this at a middle
// plane, and on the agitated bed it was about half the bound of the particles listed past it.
[[gnu::always_inline]] inline double pieceMoment(double R, double h, double rho, double edge, double far, double alpha,
                                                 double p2, double au, double aw) {
  const Piece q = pieceBeyond(R, h, rho, edge);
  return q.I_plane * alpha + (q.I_axial > q.I_plane ? q.I_axial : q.I_plane) * p2 + q.first_moment * (au + far * aw);
}

// All segments, unrolled by hand: mayBreak's loop is vectorised only without inner loops, and
// without references or arrays of locals (GCC would keep per-lane copies of them).
static_assert(kSegments == 4, "segmentMoment is written out for four segments");
[[gnu::always_inline]] inline double segmentMoment(const double* g, double first, double spacing, double run, double last,
                                                   double count, double ax, double ay, double az, double R, double h,
                                                   double rho, double alpha, double p2, double au, double aw,
                                                   double& F_sum) {
  const double *c0 = g, *c1 = g + kSegmentStride, *c2 = g + 2 * kSegmentStride, *c3 = g + 3 * kSegmentStride;
  // Resultants of the segments before 1, 2, 3, and of all four.
  const double f1x = c0[0], f1y = c0[1], f1z = c0[2], t1x = c0[3], t1y = c0[4], t1z = c0[5];
  const double f2x = f1x + c1[0], f2y = f1y + c1[1], f2z = f1z + c1[2], t2x = t1x + c1[3], t2y = t1y + c1[4], t2z = t1z + c1[5];
  const double f3x = f2x + c2[0], f3y = f2y + c2[1], f3z = f2z + c2[2], t3x = t2x + c2[3], t3y = t2y + c2[4], t3z = t2z + c2[5];
  const double fx = f3x + c3[0], fy = f3y + c3[1], fz = f3z + c3[2], tx = t3x + c3[3], ty = t3y + c3[4], tz = t3z + c3[5];
  auto hiOf = [&](double lo) { const double top = lo + (run - spacing); return top < last ? top : last; };
  const double lo0 = first, lo1 = first + run, lo2 = first + 2 * run, lo3 = first + 3 * run;
  const double hi0 = hiOf(lo0), hi1 = hiOf(lo1), hi2 = hiOf(lo2), hi3 = hiOf(lo3);
  // Each side's piece: beyond lo (+), before hi (−, the piece beyond −hi seen from −a).
  auto far = [](double lo, double hi) { const double l = lo < 0 ? -lo : lo, u = hi < 0 ? -hi : hi; return l > u ? l : u; };
  auto plus = [&](double lo, double hi) { return pieceMoment(R, h, rho, lo, far(lo, hi), alpha, p2, au, aw); };
  auto minus = [&](double lo, double hi) { return pieceMoment(R, h, rho, -hi, far(lo, hi), alpha, p2, au, aw); };
  const double s0 = segmentSide(c0, 0, 0, 0, 0, 0, 0, fx, fy, fz, tx, ty, tz, lo0, hi0, ax, ay, az, plus(lo0, hi0), minus(lo0, hi0));
  const double s1 = segmentSide(c1, f1x, f1y, f1z, t1x, t1y, t1z, fx, fy, fz, tx, ty, tz, lo1, hi1, ax, ay, az, plus(lo1, hi1),
                                minus(lo1, hi1));
  const double s2 = segmentSide(c2, f2x, f2y, f2z, t2x, t2y, t2z, fx, fy, fz, tx, ty, tz, lo2, hi2, ax, ay, az, plus(lo2, hi2),
                                minus(lo2, hi2));
  const double s3 = segmentSide(c3, f3x, f3y, f3z, t3x, t3y, t3z, fx, fy, fz, tx, ty, tz, lo3, hi3, ax, ay, az, plus(lo3, hi3),
                                minus(lo3, hi3));
  double m = count > 0 ? s0 : 0.0;
  m = (count > 1 && s1 > m) ? s1 : m;
  m = (count > 2 && s2 > m) ? s2 : m;
  m = (count > 3 && s3 > m) ? s3 : m;
  const double d = 2 * R;
  F_sum = (count > 0 ? (c0[6] + c0[7]) / (hi0 - lo0 + d) : 0.0) + (count > 1 ? (c1[6] + c1[7]) / (hi1 - lo1 + d) : 0.0) +
          (count > 2 ? (c2[6] + c2[7]) / (hi2 - lo2 + d) : 0.0) + (count > 3 ? (c3[6] + c3[7]) / (hi3 - lo3 + d) : 0.0);
  return m;
}
}  // namespace

void mayBreak(const BoundInputs& in, std::uint64_t* out) {
  // A margin of 1e-9 on the strengths covers the round-off between the force kernels' sums and
  // the contact-by-contact sums of strongestPlane.
  const double margin = 1 - 1e-9;
#pragma omp simd
  for (std::size_t i = 0; i < in.n; ++i) {
    const PlaneSegments& g = in.segments[i];
    const double R = in.radius[i], tensile = in.tensile[i];
    const double* r = in.resultant + kResultantStride * i;
    const double h = in.half[i], rho = in.density[i];
    double m, u, w, alpha, p2, au, aw;
    motionTerms(R, h, rho, in.ax[i], in.ay[i], in.az[i], in.wx[i], in.wy[i], in.wz[i], r[0], r[1], r[2], r[3], r[4], r[5], m, u,
                w, alpha, p2, au, aw);
    double F_sum = 0;
    // The moment of contacts and inertia together, each segment from its smaller side.
    const double moment = segmentMoment(in.by_segment + kSegmentSums * i, g.first, g.spacing, g.run, g.last, g.count, in.ax[i],
                                        in.ay[i], in.az[i], R, h, rho, alpha, p2, au, aw, F_sum);
    const double Fb = forceBound(m, u, w, h, R, F_sum);
    const bool holds = stressesWithin(R, Fb, moment, margin * tensile, margin * in.shear[i]);
    out[i] = (tensile > 0 && g.count > 0 && !holds) ? 1 : 0;
  }
}

void ContactSummary::add(const RigidState& st, const PlaneSegments& g, const AxialContact& c) {
  resultant.force += c.force;
  resultant.moment += g.addAt(by_segment, st.centre, st.axis, c.point, c.force);
}

bool ruledOut(const RigidState& st, const PlaneSegments& g, const ContactSummary& c, double tensile, double shear) {
  const Vec3 &F = c.resultant.force, &T = c.resultant.moment;
  const double resultant[kResultantStride] = {F.x, F.y, F.z, T.x, T.y, T.z};
  BoundInputs in{1, &st.axis.x, &st.axis.y, &st.axis.z, &st.omega.x, &st.omega.y, &st.omega.z, &st.radius, &st.half,
                 &g, resultant, c.by_segment, &st.density, &tensile, &shear};
  std::uint64_t may = 0;
  mayBreak(in, &may);
  return tensile > 0 && g.count > 0 && !may;
}

std::vector<PlaneLoad> internalLoads(const RigidState& st, const std::vector<AxialContact>& contacts,
                                     const std::vector<double>& planes, bool minus_side) {
  std::vector<PlaneLoad> out(planes.size());
  std::vector<std::pair<double, std::uint32_t>> scratch;
  internalLoads(st, contacts, planes, minus_side, out, scratch);
  return out;
}

}  // namespace needle::dem
