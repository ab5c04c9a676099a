// See MeshWall.hpp.
#include "dem/walls/MeshWall.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "dem/geometry/SegmentDistance.hpp"
#include "dem/geometry/TriangleDistance.hpp"
#include "dem/walls/BlockReduction.hpp"
#include "dem/walls/WallContactLaw.hpp"

namespace needle::dem {

namespace {
// Where the line o + t d crosses triangle t (Möller & Trumbore 1997), if it does.
bool crossing(const Vec3& o, const Vec3& d, const Triangle& t, double& at) {
  const Vec3 e1 = t[1] - t[0], e2 = t[2] - t[0], pv = cross(d, e2);
  const double det = dot(e1, pv);
  if (std::abs(det) < 1e-300) return false;
  const Vec3 tv = o - t[0];
  const double u = dot(tv, pv) / det;
  if (u < 0 || u > 1) return false;
  const Vec3 qv = cross(tv, e1);
  const double v = dot(d, qv) / det;
  if (v < 0 || u + v > 1) return false;
  at = dot(e2, qv) / det;
  return true;
}

// Edge ed of a triangle (from vertex ed to the next) as a centre, unit direction and half length.
struct EdgeSegment {
  Vec3 mid, dir;
  double half;
};
EdgeSegment edgeSegment(const Triangle& t, int ed) {
  const Vec3 v0 = t[ed], v1 = t[(ed + 1) % 3];
  const double half = 0.5 * norm(v1 - v0);
  return {0.5 * (v0 + v1), half > 0 ? (1.0 / (2 * half)) * (v1 - v0) : Vec3{}, half};
}

// Every edge shared by exactly two faces: the mesh bounds a solid, so parity tells inside.
bool closedMesh(const std::vector<Triangle>& tris) {
  std::vector<std::array<double, 6>> edges;
  for (const Triangle& t : tris)
    for (int k = 0; k < 3; ++k) {
      Vec3 a = t[k], b = t[(k + 1) % 3];
      if (std::tie(b.x, b.y, b.z) < std::tie(a.x, a.y, a.z)) std::swap(a, b);
      edges.push_back({a.x, a.y, a.z, b.x, b.y, b.z});
    }
  std::sort(edges.begin(), edges.end());
  for (std::size_t k = 0; k < edges.size();) {
    std::size_t n = 1;
    while (k + n < edges.size() && edges[k + n] == edges[k]) ++n;
    if (n != 2) return false;
    k += n;
  }
  return !edges.empty();
}
}  // namespace

MeshWall::MeshWall(std::string name, int material, std::vector<Triangle> triangles, const Vec3& axis_point, const Vec3& axis)
    : Wall(std::move(name), material), tris_(std::move(triangles)), axis_point_(axis_point), axis_((1.0 / norm(axis)) * axis) {
  reference_ = axis_point_;
  closed_ = closedMesh(tris_);
  for (const Triangle& t : tris_)
    for (const Vec3& v : t) {
      const Vec3 r = v - axis_point_;
      radius_ = std::max(radius_, norm(r - dot(r, axis_) * axis_));
    }
}

// Rotation by `angle_` about axis_ through axis_point_ (Rodrigues), then the offset.
Vec3 MeshWall::dirToLab(const Vec3& v) const {
  const double c = std::cos(angle_), s = std::sin(angle_);
  return c * v + s * cross(axis_, v) + (1 - c) * dot(axis_, v) * axis_;
}
Vec3 MeshWall::dirToBody(const Vec3& v) const {
  const double c = std::cos(angle_), s = -std::sin(angle_);
  return c * v + s * cross(axis_, v) + (1 - c) * dot(axis_, v) * axis_;
}
Vec3 MeshWall::toLab(const Vec3& b) const { return axis_point_ + dirToLab(b - axis_point_) + offset_; }
Vec3 MeshWall::toBody(const Vec3& l) const { return axis_point_ + dirToBody(l - offset_ - axis_point_); }

void MeshWall::buildBins(double reach) {
  reach_ = reach;
  Vec3 lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
  double size = 0;
  for (const Triangle& t : tris_)
    for (const Vec3& v : t) {
      lo = {std::min(lo.x, v.x), std::min(lo.y, v.y), std::min(lo.z, v.z)};
      hi = {std::max(hi.x, v.x), std::max(hi.y, v.y), std::max(hi.z, v.z)};
      size = std::max(size, norm(t[1] - t[0]));
    }
  cell_ = std::max(reach, 1e-9);
  lo_ = lo - Vec3{reach, reach, reach};
  const Vec3 ext = hi - lo_ + Vec3{reach, reach, reach};
  nb_[0] = std::max(1L, static_cast<long>(ext.x / cell_) + 1);
  nb_[1] = std::max(1L, static_cast<long>(ext.y / cell_) + 1);
  nb_[2] = std::max(1L, static_cast<long>(ext.z / cell_) + 1);
  // Keep the grid small for large meshes seen by small particles.
  while (nb_[0] * nb_[1] * nb_[2] > 4000000) {
    cell_ *= 2;
    for (int d = 0; d < 3; ++d) nb_[d] = (nb_[d] + 1) / 2;
  }
  const std::size_t cells = static_cast<std::size_t>(nb_[0] * nb_[1] * nb_[2]);
  std::vector<std::vector<std::uint32_t>> lists(cells);
  for (std::uint32_t k = 0; k < tris_.size(); ++k) {
    const Triangle& t = tris_[k];
    Vec3 a{INFINITY, INFINITY, INFINITY}, b{-INFINITY, -INFINITY, -INFINITY};
    for (const Vec3& v : t) {
      a = {std::min(a.x, v.x), std::min(a.y, v.y), std::min(a.z, v.z)};
      b = {std::max(b.x, v.x), std::max(b.y, v.y), std::max(b.z, v.z)};
    }
    const long x0 = static_cast<long>((a.x - lo_.x) / cell_), x1 = static_cast<long>((b.x - lo_.x) / cell_);
    const long y0 = static_cast<long>((a.y - lo_.y) / cell_), y1 = static_cast<long>((b.y - lo_.y) / cell_);
    const long z0 = static_cast<long>((a.z - lo_.z) / cell_), z1 = static_cast<long>((b.z - lo_.z) / cell_);
    for (long z = z0; z <= z1; ++z)
      for (long y = y0; y <= y1; ++y)
        for (long x = x0; x <= x1; ++x) lists[static_cast<std::size_t>((z * nb_[1] + y) * nb_[0] + x)].push_back(k);
  }
  cell_start_.assign(cells + 1, 0);
  cell_tris_.clear();
  for (std::size_t c = 0; c < cells; ++c) {
    cell_start_[c] = static_cast<std::uint32_t>(cell_tris_.size());
    cell_tris_.insert(cell_tris_.end(), lists[c].begin(), lists[c].end());
  }
  cell_start_[cells] = static_cast<std::uint32_t>(cell_tris_.size());
  (void)size;
}

// The triangles in the bins that the box around the core e0–e1 (body frame), padded by `pad`,
// overlaps; a triangle spanning several of those bins comes once from each.
template <class Visit>
void MeshWall::forEachTriangleNear(const Vec3& e0, const Vec3& e1, double pad, Visit&& visit) const {
  const Vec3 lo{std::min(e0.x, e1.x) - pad, std::min(e0.y, e1.y) - pad, std::min(e0.z, e1.z) - pad};
  const Vec3 hi{std::max(e0.x, e1.x) + pad, std::max(e0.y, e1.y) + pad, std::max(e0.z, e1.z) + pad};
  const long x0 = std::max(0L, static_cast<long>((lo.x - lo_.x) / cell_)), x1 = std::min(nb_[0] - 1, static_cast<long>((hi.x - lo_.x) / cell_));
  const long y0 = std::max(0L, static_cast<long>((lo.y - lo_.y) / cell_)), y1 = std::min(nb_[1] - 1, static_cast<long>((hi.y - lo_.y) / cell_));
  const long z0 = std::max(0L, static_cast<long>((lo.z - lo_.z) / cell_)), z1 = std::min(nb_[2] - 1, static_cast<long>((hi.z - lo_.z) / cell_));
  for (long z = z0; z <= z1; ++z)
    for (long y = y0; y <= y1; ++y)
      for (long x = x0; x <= x1; ++x) {
        const std::size_t cell = static_cast<std::size_t>((z * nb_[1] + y) * nb_[0] + x);
        for (std::uint32_t e = cell_start_[cell]; e < cell_start_[cell + 1]; ++e) visit(cell_tris_[e]);
      }
}

namespace {
struct Candidate {
  Vec3 axis_point, mesh_point;  // body frame
  double delta;
  std::int32_t triangle, slot;
  bool interior;                // the mesh point is inside a face
};
}  // namespace

void MeshWall::prepare() {
  if (cell_ == 0) neighborsRebuilt(*pass_.p, 0, 0);  // bins only (no neighbour build has happened yet)
}

void MeshWall::block(std::size_t b) {
  withFlags(pass_.flags, [&](auto F, auto D) { blockT<F, D>(b); });
}

template <bool F, bool D>
void MeshWall::blockT(std::size_t b) {
  Particles& p = *pass_.p;
  const MaterialTable& mt = *pass_.mt;
  const double dt = pass_.dt;
  const std::size_t n = p.size();
  const bool near = near_.valid();
  std::vector<WallContact>* rec = sums_.record(b);
  std::vector<std::uint32_t> seen;
  std::vector<Candidate> cand;
  // Only the particles that can touch before the next neighbour build, or all of them; the
  // others' histories are empty already (they were beyond the near list's reach at the build).
  const std::size_t i0 = b * kReductionBlock, i1 = std::min(n, (b + 1) * kReductionBlock);
  const std::uint32_t* it = near ? near_.begin(b) : nullptr;
  const std::uint32_t* last = near ? near_.end(b) : nullptr;
  for (std::size_t m = i0; near ? it != last : m < i1; ++m) {
    const std::size_t i = near ? *it++ : m;
    const double R = p.radius[i], h = p.half[i], R2 = R * R * (1 + 1e-12);
    const Vec3 c = toBody(p.position(i)), a = dirToBody(p.axis(i));
    const Vec3 e0 = c + h * a, e1 = c - h * a;
    seen.clear();
    cand.clear();
    forEachTriangleNear(e0, e1, R, [&](std::uint32_t k) {
      if (std::find(seen.begin(), seen.end(), k) != seen.end()) return;
      seen.push_back(k);
      const Triangle& t = tris_[k];
      const int ends = h > 0 ? 2 : 1;
      for (int s = 0; s < ends; ++s) {
        const Vec3 end = s == 0 ? e0 : e1;
        const TrianglePoint q = closestOnTriangle(end, t[0], t[1], t[2]);
        // The root only where it can come out below R (the margin covers its rounding).
        const double d2 = norm2(end - q.point);
        if (!(d2 < R2)) continue;
        const double delta = R - std::sqrt(d2);
        if (delta > 0) cand.push_back({end, q.point, delta, static_cast<std::int32_t>(k), s, q.interior});
      }
      if (h > 0)
        for (int ed = 0; ed < 3; ++ed) {
          const EdgeSegment g = edgeSegment(t, ed);
          if (g.half <= 0) continue;
          const SegmentPair sp = closestPoints(c, a, h, g.mid, g.dir, g.half);
          if (std::abs(sp.s) >= h) continue;  // an end: covered by the face test
          const double d2 = norm2(sp.p1 - sp.p2);
          if (!(d2 < R2)) continue;
          const double delta = R - std::sqrt(d2);
          if (delta > 0) cand.push_back({sp.p1, sp.p2, delta, static_cast<std::int32_t>(k), 2 + ed, false});
        }
    });
    // Face contacts always count; an edge or vertex contact counts only when no deeper
    // contact lies within one radius of it on the particle (else it is the seam between
    // two triangles of one surface, or the same edge seen from both of its triangles).
    std::sort(cand.begin(), cand.end(), [](const Candidate& x, const Candidate& y) { return x.delta > y.delta; });
    Candidate accepted[kMaxContacts];
    History next[kMaxContacts];
    int used = 0;
    const History* old = &history_[i * kMaxContacts];
    auto& q = sums_.parts[b];
    const PairProperties& pp = mt.pair(p.material[i], material_);
    for (const Candidate& k : cand) {
      if (used == kMaxContacts) break;
      bool duplicate = false;
      for (int u = 0; u < used && !duplicate; ++u)
        duplicate = (!k.interior || accepted[u].triangle == k.triangle) && norm2(k.axis_point - accepted[u].axis_point) < R * R;
      if (duplicate) continue;
      History hist{k.triangle, k.slot, {}};
      for (int o = 0; o < kMaxContacts; ++o)
        if (old[o].triangle == k.triangle && old[o].slot == k.slot) hist.xi = old[o].xi;
      const Vec3 A = toLab(k.axis_point), Q = toLab(k.mesh_point);
      Vec3 normal = A - Q;
      const double dist = norm(normal);
      if (dist > 1e-12 * R) {
        normal = (1.0 / dist) * normal;
      } else {  // the axis touches the surface: use the face normal, towards the particle centre
        const Triangle& t = tris_[k.triangle];
        normal = dirToLab(cross(t[1] - t[0], t[2] - t[0]));
        normal = (1.0 / norm(normal)) * normal;
        if (dot(normal, p.position(i) - Q) < 0) normal = -normal;
      }
      const Vec3 wall_velocity = omega_ * cross(axis_, Q - reference_) + velocity_;
      Vec3 point;
      const Vec3 force = wallContact<F, D>(p, i, A, normal, k.delta, wall_velocity, pp, hist.xi, dt, point);
      addReaction(q, force, point, reference_);
      if (rec) rec->push_back({static_cast<std::uint32_t>(i), point, force});
      accepted[used] = k;
      next[used++] = hist;
    }
    for (int u = used; u < kMaxContacts; ++u) next[u] = History{};
    std::copy(next, next + kMaxContacts, &history_[i * kMaxContacts]);
  }
}

void MeshWall::advance(double dt) {
  // No mesh point moves further in a step than its farthest vertex from the axis turns.
  near_.wallMoved(dt * (std::abs(omega_) * radius_ + norm(velocity_)));
  work_ += (omega_ * dot(-torque_, axis_) + dot(-force_, velocity_)) * dt;
  angle_ += omega_ * dt;
  offset_ += dt * velocity_;
  reference_ = axis_point_ + offset_;
}

void MeshWall::resize(std::size_t particles) {
  history_.resize(particles * kMaxContacts);
  near_.invalidate();
}

// The bins are sized by the longest particle, which only changes when particles do (and then
// only gets shorter: breakage); checking at each neighbour build keeps that out of every step,
// where the serial maximum over all particles took most of the wall's time.
void MeshWall::neighborsRebuilt(const Particles& p, double within, double travel) {
  double reach = 0;
  for (std::size_t i = 0; i < p.size(); ++i) reach = std::max(reach, p.length[i]);
  if (cell_ == 0 || reach > reach_) buildBins(reach);
  if (within > 0) near_.refresh(p.size(), within, travel, [&](std::size_t i) { return gapBound(p, i, within); });
}

// The gap between particle i and the mesh, if it is below `within` (else `within`): the
// distance of its core from the nearest triangle (the nearer of its ends' distances from the
// face and its distance from the edges, zero where it pierces the face), less R.
double MeshWall::gapBound(const Particles& p, std::size_t i, double within) const {
  const double R = p.radius[i], h = p.half[i], pad = R + within;
  const Vec3 c = toBody(p.position(i)), a = dirToBody(p.axis(i));
  const Vec3 e0 = c + h * a, e1 = c - h * a;
  double dist = pad;
  bool pierced = false;
  forEachTriangleNear(e0, e1, pad, [&](std::uint32_t k) {
    const Triangle& t = tris_[k];
    double at;
    if (h > 0 && crossing(e1, e0 - e1, t, at) && at >= 0 && at <= 1) pierced = true;
    if (pierced) return;
    for (const Vec3& end : {e0, e1}) dist = std::min(dist, norm(end - closestOnTriangle(end, t[0], t[1], t[2]).point));
    for (int ed = 0; ed < 3; ++ed) {
      const EdgeSegment g = edgeSegment(t, ed);
      if (!(g.half > 0)) continue;
      const SegmentPair sp = closestPoints(c, a, h, g.mid, g.dir, g.half);
      dist = std::min(dist, norm(sp.p1 - sp.p2));
    }
  });
  if (pierced) return -R;
  return dist - R;
}

void MeshWall::permute(const std::vector<std::uint32_t>& order) {
  std::vector<History> moved(order.size() * kMaxContacts);
  for (std::size_t i = 0; i < order.size(); ++i)
    std::copy_n(&history_[order[i] * kMaxContacts], kMaxContacts, &moved[i * kMaxContacts]);
  history_ = std::move(moved);
  near_.invalidate();
}

// Mesh contacts of a daughter's new end are not offset (a known limitation: a split on a mesh
// can add elastic energy).
void MeshWall::splitHistory(const Particles& p, std::size_t parent, std::size_t daughter) {
  history_.resize(p.size() * kMaxContacts);
  near_.addDaughter(parent, daughter, p.size());
  History* a = &history_[parent * kMaxContacts];
  History* b = &history_[daughter * kMaxContacts];
  for (int k = 0; k < kMaxContacts; ++k) {
    b[k] = a[k].slot == 0 ? a[k] : History{};  // slot 0: the +axis end
    if (a[k].slot != 1) a[k] = History{};      // slot 1: the −axis end stays; edge contacts restart
  }
}


bool MeshWall::blocks(const Vec3& centre, const Vec3& axis, double h, double R) const {
  const Vec3 c = toBody(centre), a = dirToBody(axis);
  // Segment–triangle distance: zero if the core crosses the face, else attained at a core end
  // against the face or along the core against an edge.
  for (const Triangle& t : tris_) {
    double at = 0;
    if (crossing(c, a, t, at) && std::abs(at) <= h) return true;
    for (const Vec3& e : {c + h * a, c - h * a})
      if (norm2(closestOnTriangle(e, t[0], t[1], t[2]).point - e) < R * R * (1 - 2 * kTouching)) return true;
    for (int k = 0; k < 3; ++k) {
      const Vec3 mid = 0.5 * (t[k] + t[(k + 1) % 3]), d = t[(k + 1) % 3] - t[k];
      const double len = norm(d);
      if (len == 0) continue;
      const SegmentPair sp = closestPoints(c, a, h, mid, (1.0 / len) * d, 0.5 * len);
      if (norm2(sp.p1 - sp.p2) < R * R * (1 - 2 * kTouching)) return true;
    }
  }
  if (!closed_) return false;
  int crossings = 0;
  const Vec3 ray = (1.0 / norm(Vec3{0.5377, 0.6781, 0.4999})) * Vec3{0.5377, 0.6781, 0.4999};  // off any mesh symmetry
  for (const Triangle& t : tris_) {
    double at = 0;
    if (crossing(c, ray, t, at) && at > 0) ++crossings;
  }
  return crossings % 2 == 1;
}

void MeshWall::clearHistory(std::size_t i) { std::fill_n(&history_[i * kMaxContacts], kMaxContacts, History{}); }

void MeshWall::save(std::vector<double>& out) const {
  for (double v : {omega_, angle_, velocity_.x, velocity_.y, velocity_.z, offset_.x, offset_.y, offset_.z, work_, force_.x,
                   force_.y, force_.z, torque_.x, torque_.y, torque_.z})
    out.push_back(v);
  out.push_back(static_cast<double>(history_.size()));
  for (const History& h : history_)
    for (double v : {static_cast<double>(h.triangle), static_cast<double>(h.slot), h.xi.x, h.xi.y, h.xi.z}) out.push_back(v);
}

void MeshWall::load(const double*& in) {
  near_.invalidate();  // the particles moved since the neighbour build the checkpoint holds
  omega_ = in[0];
  angle_ = in[1];
  velocity_ = {in[2], in[3], in[4]};
  offset_ = {in[5], in[6], in[7]};
  work_ = in[8];
  force_ = {in[9], in[10], in[11]};
  torque_ = {in[12], in[13], in[14]};
  in += 15;
  const auto n = static_cast<std::size_t>(*in++);
  history_.resize(n);
  for (History& h : history_) {
    h.triangle = static_cast<std::int32_t>(in[0]);
    h.slot = static_cast<std::int32_t>(in[1]);
    h.xi = {in[2], in[3], in[4]};
    in += 5;
  }
  reference_ = axis_point_ + offset_;
}

}  // namespace needle::dem
