// See InternalLoads.hpp.
#include "dem/breakage/InternalLoads.hpp"

#include <cmath>
#include <numbers>

namespace needle::dem {

Piece pieceBeyond(double R, double h, double rho, double s) {
  const double pi = std::numbers::pi;
  const double lc = h - s;                              // cylinder part of the piece
  const double mc = rho * pi * R * R * lc, mh = rho * 2.0 / 3.0 * pi * R * R * R;
  const double zc = 0.5 * (s + h), zh = h + 3.0 * R / 8.0;  // their centres of mass
  Piece p;
  p.mass = mc + mh;
  p.zeta_cm = (mc * zc + mh * zh) / p.mass;
  p.I_axial = mc * R * R / 2 + mh * 2.0 / 5.0 * R * R;
  p.I_transverse = mc * (lc * lc / 12 + R * R / 4) + mc * (zc - p.zeta_cm) * (zc - p.zeta_cm) + mh * 83.0 / 320.0 * R * R +
                   mh * (zh - p.zeta_cm) * (zh - p.zeta_cm);
  return p;
}

std::vector<double> breakagePlanes(double R, double h, double spacing) {
  const double range = h - R;  // |s| <= h − R keeps both tip-to-cut lengths >= 2R
  if (range < 0 || !(spacing > 0)) return {};
  const int n = static_cast<int>(std::floor(2 * range / spacing + 1e-9)) + 1;
  std::vector<double> s(n);
  for (int k = 0; k < n; ++k) s[k] = (k - 0.5 * (n - 1)) * spacing;
  return s;
}

namespace {
// I ω for an axisymmetric inertia about an axis a.
Vec3 apply(double Ia, double It, const Vec3& a, const Vec3& w) { return It * w + (Ia - It) * dot(a, w) * a; }
Vec3 solve(double Ia, double It, const Vec3& a, const Vec3& t) { return (1.0 / It) * t + (1.0 / Ia - 1.0 / It) * dot(a, t) * a; }
}  // namespace

std::vector<PlaneLoad> internalLoads(const RigidState& st, const std::vector<AxialContact>& contacts,
                                     const std::vector<double>& planes, bool minus_side) {
  const double R = st.radius, h = st.half, pi = std::numbers::pi;
  // The whole particle's motion, from the same forces the pieces see.
  const Piece whole = pieceBeyond(R, h, st.density, -h);  // the cylinder and one cap ...
  const double m_cap = st.density * 2.0 / 3.0 * pi * R * R * R;
  const double m = whole.mass + m_cap;                    // ... plus the other cap
  double Ia = 0, It = 0;
  {
    const double l = 2 * h, mc = st.density * pi * R * R * l;
    Ia = mc * R * R / 2 + 2 * m_cap * 2.0 / 5.0 * R * R;
    It = mc * (l * l / 12 + R * R / 4) + 2 * m_cap * (2 * R * R / 5 + l * l / 4 + 3 * l * R / 8);
  }
  Vec3 F_all = m * st.gravity, tau_all;
  for (const auto& c : contacts) {
    F_all += c.force;
    tau_all += cross(c.point - st.centre, c.force);
  }
  const Vec3 acc = (1.0 / m) * F_all;
  const Vec3 alpha = solve(Ia, It, st.axis, tau_all - cross(st.omega, apply(Ia, It, st.axis, st.omega)));

  std::vector<PlaneLoad> out;
  out.reserve(planes.size());
  const double sgn = minus_side ? -1.0 : 1.0;
  const Vec3 a = sgn * st.axis;  // the piece lies beyond the plane along a
  const double A = pi * R * R, I = pi * R * R * R * R / 4, Ip = pi * R * R * R * R / 2;
  for (double s_lab : planes) {
    const double s = sgn * s_lab;  // in the piece's own axial coordinate
    const Piece pc = pieceBeyond(R, h, st.density, s);
    Vec3 Fc, Tc;  // contact forces on the piece, and their moments about the particle centre
    for (const auto& c : contacts) {
      const Vec3 r = c.point - st.centre;
      if (dot(r, a) > s) {
        Fc += c.force;
        Tc += cross(r, c.force);
      }
    }
    const Vec3 rcm = pc.zeta_cm * a;
    const Vec3 acm = acc + cross(alpha, rcm) + cross(st.omega, cross(st.omega, rcm));
    const Vec3 F_int = pc.mass * acm - Fc - pc.mass * st.gravity;
    // Moments about the piece's centre of mass: I α + ω × Iω = M_int + (P − CM) × F_int + Σ (x_c − CM) × F_c.
    const Vec3 P_rel = s * a - rcm;  // plane centre relative to the piece CM
    const Vec3 contact_moment = Tc - cross(rcm, Fc);
    const Vec3 dyn = apply(pc.I_axial, pc.I_transverse, st.axis, alpha) +
                     cross(st.omega, apply(pc.I_axial, pc.I_transverse, st.axis, st.omega));
    const Vec3 M_int = dyn - contact_moment - cross(P_rel, F_int);
    PlaneLoad L;
    L.s = s_lab;
    L.force = F_int;
    L.moment = M_int;
    const double along = dot(F_int, a);
    L.N = -along;  // the − piece pulling the + piece back is tension
    L.V = norm(F_int - along * a);
    L.T = std::abs(dot(M_int, a));
    L.M = norm(M_int - dot(M_int, a) * a);
    L.sigma = L.N / A + L.M * R / I;
    L.tau = 4 * L.V / (3 * A) + L.T * R / Ip;
    out.push_back(L);
  }
  return out;
}

}  // namespace needle::dem
