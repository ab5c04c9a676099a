// See PlaneContacts.hpp. Compiled with the batched loops' options (dem/CMakeLists.txt).
#include "dem/walls/PlaneContacts.hpp"

#include <cmath>

#include "dem/contact/HertzMindlin.hpp"

namespace needle::dem {

namespace {

// One core end (at c + s·a) of a particle whose capsule reaches the plane: its overlap, then
// (pushing) the law, as PlaneWall's loop and wallContact wrote it for one contact. `push`: the
// end pushes (the law's results are valid); `touch`: the end overlaps the plane at all.
template <bool kFriction, bool kDamping>
[[gnu::always_inline]] inline void endContact(const PlaneView& w, double cx, double cy, double cz, double ax, double ay,
                                              double az, double s, double R, double m, double vx, double vy, double vz,
                                              double wx, double wy, double wz, double Y, double G, double mu, double beta,
                                              double dt, double& ex, double& ey, double& ez, double& off, double& touch,
                                              double& push, double& fx, double& fy, double& fz, double& tx, double& ty,
                                              double& tz, double& px, double& py, double& pz) {
  const double nx = w.normal.x, ny = w.normal.y, nz = w.normal.z;
  const double endx = cx + ax * s, endy = cy + ay * s, endz = cz + az * s;
  const double raw = R - ((endx - w.point.x) * nx + (endy - w.point.y) * ny + (endz - w.point.z) * nz);
  touch = raw > 0 ? 1.0 : 0.0;
  // pushingOverlap: the overlap beyond the one the end was born with.
  const double kept = off > 0 ? (raw < off ? raw : off) : off;
  const double delta = off > 0 ? raw - kept : raw;
  push = (raw > 0 && delta > 0) ? 1.0 : 0.0;
  off = raw > 0 ? kept : 0.0;
  // wallContact: the point, its arm and velocity, the law.
  const double lever = R - 0.5 * delta;
  px = endx - nx * lever, py = endy - ny * lever, pz = endz - nz * lever;
  const double rx = px - cx, ry = py - cy, rz = pz - cz;
  const double ux = (vx + (wy * rz - wz * ry)) - w.velocity.x, uy = (vy + (wz * rx - wx * rz)) - w.velocity.y,
               uz = (vz + (wx * ry - wy * rx)) - w.velocity.z;
  double sx = ex, sy = ey, sz = ez;
  hertzMindlinComponents<kFriction, kDamping>(Y, G, mu, beta, nx, ny, nz, delta, ux, uy, uz, R, m, sx, sy, sz, dt, fx, fy, fz);
  tx = ry * fz - rz * fy, ty = rz * fx - rx * fz, tz = rx * fy - ry * fx;
  ex = push > 0 ? sx : 0.0, ey = push > 0 ? sy : 0.0, ez = push > 0 ? sz : 0.0;
}

}  // namespace

template <bool kFriction, bool kDamping>
void planeContacts(const Particles& p, const PlaneView& wall, const std::uint32_t* near, int count, const std::uint32_t* slot,
                   const double* entries, double dt, PlaneEnds& out) {
  const double *X = p.x.data(), *Y = p.y.data(), *Z = p.z.data(), *AX = p.ax.data(), *AY = p.ay.data(), *AZ = p.az.data();
  const double *H = p.half.data(), *R = p.radius.data(), *M = p.mass.data();
  const double *VX = p.vx.data(), *VY = p.vy.data(), *VZ = p.vz.data(), *WX = p.wx.data(), *WY = p.wy.data(), *WZ = p.wz.data();
  const PlaneView w = wall;  // a local copy: the loop's stores cannot change it (as LawView)
  // Gathered first, in order, into columns the loop reads contiguously: each particle's 64-bit
  // index, its entry (the springs of ends 0 and 1, their birth overlaps) and the law's
  // properties for its material. With 32-bit indices, the entries read through their slots, or
  // the properties through the material, GCC 12 does not vectorise the loop.
  std::uint64_t index[PlaneEnds::kChunk];
  double in[8][PlaneEnds::kChunk], props[4][PlaneEnds::kChunk];
  for (int q = 0; q < count; ++q) {
    const std::uint32_t i = near[q];
    index[q] = i;
    const double* entry = entries + 8 * static_cast<std::size_t>(slot[i]);
    for (int k = 0; k < 8; ++k) in[k][q] = entry[k];
    const std::size_t mat = static_cast<std::size_t>(p.material[i]);
    props[0][q] = wall.Ystar[mat], props[1][q] = wall.Gstar[mat], props[2][q] = wall.mu[mat], props[3][q] = wall.beta[mat];
  }
#pragma omp simd
  for (int q = 0; q < count; ++q) {
    const std::size_t i = index[q];
    const double cx = X[i], cy = Y[i], cz = Z[i], ax = AX[i], ay = AY[i], az = AZ[i], h = H[i], r = R[i];
    const double reaches = capsulePlaneGap(cx, cy, cz, ax, ay, az, h, r, w.point, w.normal) < 0 ? 1.0 : 0.0;
    const double Yp = props[0][q], Gp = props[1][q], mup = props[2][q], bp = props[3][q];
    double e0x = in[0][q], e0y = in[1][q], e0z = in[2][q], e1x = in[3][q], e1y = in[4][q], e1z = in[5][q], off0 = in[6][q],
           off1 = in[7][q];
    const double off1_in = off1;
    double touch0, push0, touch1, push1;  // 1 or 0 (doubles: a byte would set the vector length to 64 lanes)
    double f0x, f0y, f0z, t0x, t0y, t0z, p0x, p0y, p0z, f1x, f1y, f1z, t1x, t1y, t1z, p1x, p1y, p1z;
    endContact<kFriction, kDamping>(w, cx, cy, cz, ax, ay, az, h, r, M[i], VX[i], VY[i], VZ[i], WX[i], WY[i], WZ[i], Yp, Gp, mup,
                                    bp, dt, e0x, e0y, e0z, off0, touch0, push0, f0x, f0y, f0z, t0x, t0y, t0z, p0x, p0y, p0z);
    endContact<kFriction, kDamping>(w, cx, cy, cz, ax, ay, az, -h, r, M[i], VX[i], VY[i], VZ[i], WX[i], WY[i], WZ[i], Yp, Gp,
                                    mup, bp, dt, e1x, e1y, e1z, off1, touch1, push1, f1x, f1y, f1z, t1x, t1y, t1z, p1x, p1y,
                                    p1z);
    // A sphere has one end: its second holds no spring and keeps its overlap; a particle not
    // reaching the plane, or none of whose ends touch, forgets its history.
    const double two = h > 0 ? 1.0 : 0.0;
    touch1 = touch1 * two, push1 = push1 * two;
    off1 = two > 0 ? off1 : off1_in;
    const double keep = reaches * (touch0 + touch1 > 0 ? 1.0 : 0.0);
    push0 = push0 * keep, push1 = push1 * keep;
    // The entry's new values (stored by the caller: GCC 12 does not scatter for this machine).
    out.entry[0][q] = push0 > 0 ? e0x : 0.0, out.entry[1][q] = push0 > 0 ? e0y : 0.0, out.entry[2][q] = push0 > 0 ? e0z : 0.0;
    out.entry[3][q] = push1 > 0 ? e1x : 0.0, out.entry[4][q] = push1 > 0 ? e1y : 0.0, out.entry[5][q] = push1 > 0 ? e1z : 0.0;
    out.entry[6][q] = keep > 0 ? off0 : 0.0, out.entry[7][q] = keep > 0 ? off1 : 0.0;
    out.active[0][q] = push0 > 0, out.active[1][q] = push1 > 0;
    out.f[0][0][q] = f0x, out.f[0][1][q] = f0y, out.f[0][2][q] = f0z;
    out.t[0][0][q] = t0x, out.t[0][1][q] = t0y, out.t[0][2][q] = t0z;
    out.point[0][0][q] = p0x, out.point[0][1][q] = p0y, out.point[0][2][q] = p0z;
    out.f[1][0][q] = f1x, out.f[1][1][q] = f1y, out.f[1][2][q] = f1z;
    out.t[1][0][q] = t1x, out.t[1][1][q] = t1y, out.t[1][2][q] = t1z;
    out.point[1][0][q] = p1x, out.point[1][1][q] = p1y, out.point[1][2][q] = p1z;
  }
}

void planeGaps(const Particles& p, const Vec3& point, const Vec3& normal, double* gap) {
  const double *X = p.x.data(), *Y = p.y.data(), *Z = p.z.data(), *AX = p.ax.data(), *AY = p.ay.data(), *AZ = p.az.data();
  const double *H = p.half.data(), *R = p.radius.data();
  const Vec3 P = point, N = normal;  // local copies: the loop's stores cannot change them
  const std::size_t n = p.size();
#pragma omp simd
  for (std::size_t i = 0; i < n; ++i) gap[i] = capsulePlaneGap(X[i], Y[i], Z[i], AX[i], AY[i], AZ[i], H[i], R[i], P, N);
}

template void planeContacts<true, true>(const Particles&, const PlaneView&, const std::uint32_t*, int, const std::uint32_t*,
                                        const double*, double, PlaneEnds&);
template void planeContacts<true, false>(const Particles&, const PlaneView&, const std::uint32_t*, int, const std::uint32_t*,
                                         const double*, double, PlaneEnds&);
template void planeContacts<false, true>(const Particles&, const PlaneView&, const std::uint32_t*, int, const std::uint32_t*,
                                         const double*, double, PlaneEnds&);
template void planeContacts<false, false>(const Particles&, const PlaneView&, const std::uint32_t*, int, const std::uint32_t*,
                                          const double*, double, PlaneEnds&);

}  // namespace needle::dem
