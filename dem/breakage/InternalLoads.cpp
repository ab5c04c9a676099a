// See InternalLoads.hpp.
#include "dem/breakage/InternalLoads.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace needle::dem {

Piece pieceBeyond(double R, double h, double rho, double s) {
  const double pi = std::numbers::pi;
  const double lc = h - s;                              // cylinder part of the piece
  const double mc = rho * pi * R * R * lc, mh = rho * 2.0 / 3.0 * pi * R * R * R;
  Piece p;
  p.mass = mc + mh;
  p.first_moment = mc * lc / 2 + mh * (lc + 3.0 * R / 8.0);  // hemisphere CM 3R/8 beyond its base
  p.I_axial = mc * R * R / 2 + mh * 2.0 / 5.0 * R * R;
  // Cylinder about an end diameter: m (l²/3 + R²/4); hemisphere about its base diameter 2/5 m R²,
  // moved to the plane through its CM (parallel axes).
  p.I_plane = mc * (lc * lc / 3 + R * R / 4) + mh * (2.0 / 5.0 * R * R + lc * lc + 3.0 / 4.0 * R * lc);
  return p;
}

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

// A bound on the loads at any plane from the terms of the balance below. The loads are those
// of either piece, so |F_int| and |M_int| are at most the mean of the two pieces' bounds:
//   |F_int| ≤ ½ [m|u| + m(h+R)|w| + Σ|F_c|]
//   |M_int| ≤ J|α| + max(Ia, J)|p2| + ½ m L (|a×u| + h|a×w|) + ½ max_s Σ|F_c| (|z_c − s| + R)
// (J, Ia of the largest piece, which bounds each piece; z_c the axial coordinate of contact
// c, each contact acting on one of the two pieces; `lever` is the last sum). True when neither
// strength can be reached.
bool firstBoundHolds(const RigidState& st, const SideFrame& f, double F_sum, double lever, double tensile, double shear) {
  const double R = st.radius, h = st.half, L = 2 * (h + R);
  const Section sec(R);
  const Piece big = pieceBeyond(R, h, st.density, -h);
  const double Fb = 0.5 * (f.mass * norm(f.u) + f.mass * (h + R) * norm(f.w) + F_sum);
  const double Mb = big.I_plane * norm(f.alpha) + std::max(big.I_axial, big.I_plane) * norm(f.p2) +
                    0.5 * f.mass * L * (norm(f.au) + h * norm(f.aw)) + 0.5 * lever;
  return Fb * sec.per_area + Mb * sec.bending <= tensile && Fb * sec.shear + Mb * sec.torsion <= shear;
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

// Bounds on σ and τ over the whole range [s_lo, s_hi] of planes. Between two consecutive
// contacts the loads are F = F_L(s) + f2 s² and M = M_L(s) + (g2 + g3 s) s² with F_L, M_L
// linear in s; |F_L|/A + |M_L| R/I is convex there, so its largest value is at an end of the
// interval, and the rest is at most s_max² |f2| and s_max² (|g2| + s_max |g3|). With
// σ ≤ |F|/A + |M| R/I and τ ≤ 4|F|/(3A) + |M| R/I_p this bounds every plane — and, unlike the
// per-contact bound, keeps the cancellation between the contacts on either side, which is
// what makes the loads of a particle squeezed from all sides small.
StressBound boundOverRange(const RigidState& st, const Vec3& a, const LoadPolynomials& P,
                           std::span<const AxialContact> contacts,
                           const std::vector<std::pair<double, std::uint32_t>>& order, double s_lo, double s_hi,
                           const Section& sec) {
  const double s_max = std::max(std::abs(s_lo), std::abs(s_hi));
  const double Fq = s_max * s_max * norm(P.f2), Mq = s_max * s_max * (norm(P.g2) + s_max * norm(P.g3));
  SweepTerms t{P.f0, P.g0, P.g1};
  double sigma = 0, tau = 0;
  auto at = [&](double s) {
    const double F = norm(t.F0 + s * P.f1) + Fq, M = norm(t.M0 + s * t.M1) + Mq;
    sigma = std::max(sigma, F * sec.per_area + M * sec.bending);
    tau = std::max(tau, F * sec.shear + M * sec.torsion);
  };
  std::size_t next = 0;
  for (; next < order.size() && order[next].first > s_hi; ++next) t.pass(st, a, contacts[order[next].second]);
  at(s_hi);
  for (; next < order.size() && order[next].first > s_lo; ++next) {
    const double z = order[next].first;
    at(z);  // the end of the interval above the contact, then the start of the one below
    t.pass(st, a, contacts[order[next].second]);
    at(z);
  }
  at(s_lo);
  return {sigma, tau};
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
                              double tensile, double shear, std::vector<std::pair<double, std::uint32_t>>& order,
                              const ContactSummary* summary) {
  const Section sec(st.radius);
  StrongestPlane best;
  const SideFrame f = summary ? sideFrame(st, summary->force, summary->moment, false) : sideFrame(st, contacts, false);
  const Vec3& a = f.a;
  // Most particles in a bed are far from breaking and end at the first bound, before any
  // plane is visited.
  if (!planes.empty()) {
    const double s_lo = planes.front(), s_hi = planes.back();
    // Σ|F_c| |z_c − s| is convex in s, so over the planes it is largest at the first or the last.
    double F_sum = 0, lever_lo = 0, lever_hi = 0;
    for (const auto& c : contacts) {
      const double fc = norm(c.force), z = dot(c.point - st.centre, st.axis);
      F_sum += fc;
      lever_lo += fc * std::abs(z - s_lo);
      lever_hi += fc * std::abs(z - s_hi);
    }
    if (firstBoundHolds(st, f, F_sum, std::max(lever_lo, lever_hi) + st.radius * F_sum, tensile, shear)) {
      best.bounded = true;
      return best;
    }
  }
  const LoadPolynomials P = loadPolynomials(st, f);
  orderAlong(st, a, contacts, order);
  best.ordered = true;
  // Then the tighter bound with the contacts in order (on the agitated bed the one above is
  // about 13x the largest stress of the particles it lets through, this one about 1.16x).
  if (!planes.empty()) {
    const StressBound b = boundOverRange(st, a, P, contacts, order, planes.front(), planes.back(), sec);
    if (b.sigma <= tensile && b.tau <= shear) {
      best.bounded = true;
      return best;
    }
  }
  forEachPlane(st, f, P, contacts, planes, order, [&](std::size_t k, const Vec3& F, const Vec3& M) {
    // A plane can only win where σ > r σ_t or τ > r τ_s for the ratio r to beat; test that
    // without square roots (σ − N/A = |M_b| R/I ≥ 0), since nearly every plane fails it.
    const double r = best.ratio, N = -dot(F, a), T = dot(M, a);
    const double V2 = std::max(0.0, dot(F, F) - N * N), Mb2 = std::max(0.0, dot(M, M) - T * T);
    const double need_b = r * tensile - N * sec.per_area, need_v = r * shear - std::abs(T) * sec.torsion;
    const bool may_t = need_b < 0 || Mb2 * sec.bending * sec.bending > need_b * need_b;
    const bool may_s = need_v < 0 || V2 * sec.shear * sec.shear > need_v * need_v;
    if (!may_t && !may_s) return;
    const double sigma = N * sec.per_area + std::sqrt(Mb2) * sec.bending;
    const double tau = std::sqrt(V2) * sec.shear + std::abs(T) * sec.torsion;
    const double rs = sigma / tensile, rt = tau / shear;
    if (std::max(rs, rt) > r) {
      best.ratio = std::max(rs, rt);
      best.plane = static_cast<int>(k);
      best.sigma = sigma;
      best.tau = tau;
      best.mode = rs >= rt ? 1 : 2;
    }
  });
  return best;
}

bool ruledOut(const RigidState& st, const ContactSummary& c, double s_lo, double s_hi, double tensile, double shear) {
  // |z_c − s| <= |z_c| + max(|s_lo|, |s_hi|) for every plane s; a margin of 1e-9 covers the
  // round-off between this summary and the contact-by-contact sums of strongestPlane.
  const double reach = std::max(std::abs(s_lo), std::abs(s_hi));
  const double lever = c.lever_sum + (reach + st.radius) * c.force_sum;
  const double m = 1 - 1e-9;
  return firstBoundHolds(st, sideFrame(st, c.force, c.moment, false), c.force_sum, lever, m * tensile, m * shear);
}

StressBound stressBound(const RigidState& st, std::span<const AxialContact> contacts, std::span<const double> planes,
                        std::vector<std::pair<double, std::uint32_t>>& order) {
  if (planes.empty()) return {};
  const SideFrame f = sideFrame(st, contacts, false);
  orderAlong(st, f.a, contacts, order);
  return boundOverRange(st, f.a, loadPolynomials(st, f), contacts, order, planes.front(), planes.back(), Section(st.radius));
}

std::vector<PlaneLoad> internalLoads(const RigidState& st, const std::vector<AxialContact>& contacts,
                                     const std::vector<double>& planes, bool minus_side) {
  std::vector<PlaneLoad> out(planes.size());
  std::vector<std::pair<double, std::uint32_t>> scratch;
  internalLoads(st, contacts, planes, minus_side, out, scratch);
  return out;
}

}  // namespace needle::dem
