// See PrimitiveWalls.hpp.
#include "dem/walls/PrimitiveWalls.hpp"
#include "dem/walls/BlockReduction.hpp"

#include <algorithm>
#include <array>

#include "dem/geometry/SegmentDistance.hpp"
#include "dem/walls/PlaneContacts.hpp"
#include "dem/walls/WallContactLaw.hpp"

namespace needle::dem {

namespace {
// A contact end born touching (breakage) pushes only with the overlap beyond the one it was
// born with; the offset shrinks as the bodies separate. False while nothing is left to push.
bool pushingOverlap(double& delta, double& offset) {
  if (offset > 0) {
    offset = std::min(offset, delta);
    delta -= offset;
  }
  return delta > 0;
}

// The checkpoint record of an analytic wall: its point, work, force, motion and end histories.
void saveAnalytic(std::vector<double>& out, const Vec3& point, double work, const Vec3& force, const LinearMotion& motion,
                  const EndHistories& hist) {
  for (double v : {point.x, point.y, point.z, work, force.x, force.y, force.z}) out.push_back(v);
  motion.save(out);
  hist.save(out);
}

void loadAnalytic(const double*& in, Vec3& point, double& work, Vec3& force, LinearMotion& motion, EndHistories& hist) {
  point = {in[0], in[1], in[2]};
  work = in[3];
  force = {in[4], in[5], in[6]};
  in += 7;
  motion.load(in);
  hist.load(in);
}

}  // namespace

PlaneWall::PlaneWall(std::string name, int material, const Vec3& point, const Vec3& normal)
    : Wall(std::move(name), material), point_(point), normal_((1.0 / norm(normal)) * normal) {
  reference_ = point_;
}

double PlaneWall::gap(const Particles& p, std::size_t i) const {
  return capsulePlaneGap(p.x[i], p.y[i], p.z[i], p.ax[i], p.ay[i], p.az[i], p.half[i], p.radius[i], point_, normal_);
}

void PlaneWall::neighborsRebuilt(const Particles& p, double reach, double travel) {
  std::vector<double> gaps(p.size());
  planeGaps(p, point_, normal_, gaps.data());
  near_.refresh(p.size(), reach, travel, [&](std::size_t i) { return gaps[i]; });
  // The near loop keeps an entry for every near particle (applyT); the particles no longer near
  // give theirs back (they hold nothing: a particle a skin away does not touch).
  auto next = near_.all().begin();
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (next != near_.all().end() && *next == i) {
      ++next;
      continue;
    }
    if (hist_.has(i) && hist_.empty(i)) hist_.clear(i);
  }
}

// The law's properties per particle material against the wall's, as columns for the vectorised
// loop (PlaneContacts).
void PlaneWall::prepare() {
  const MaterialTable& mt = *pass_.mt;
  const std::size_t materials = mt.size();
  props_.resize(4 * materials);
  for (std::size_t a = 0; a < materials; ++a) {
    const PairProperties& pp = mt.pair(static_cast<int>(a), material_);
    props_[a] = pp.Ystar, props_[materials + a] = pp.Gstar, props_[2 * materials + a] = pp.mu, props_[3 * materials + a] = pp.beta;
  }
}

void PlaneWall::block(std::size_t b) {
  withFlags(pass_.flags, [&](auto F, auto D) { blockT<F, D>(b); });
}

template <bool F, bool D>
void PlaneWall::blockT(std::size_t b) {
  Particles& p = *pass_.p;
  const MaterialTable& mt = *pass_.mt;
  const double dt = pass_.dt;
  const std::size_t n = p.size();
  // The contacts of particle i, whose gap is negative; a particle that does not touch forgets
  // its history.
  auto contacts = [&](std::size_t i, WallPartial& q, std::vector<WallContact>* rec) {
    const double h = p.half[i];
    const PairProperties& pp = mt.pair(p.material[i], material_);
    const Vec3 c = p.position(i), a = p.axis(i);
    const int ends = h > 0 ? 2 : 1;
    EndHistories::Entry& H = hist_.at(i);
    bool touching = false;
    for (int e = 0; e < 2; ++e) {
      Vec3* xi = reinterpret_cast<Vec3*>(H.xi + 3 * e);
      if (e >= ends) {
        *xi = Vec3{};
        continue;
      }
      const Vec3 end = c + (e == 0 ? h : -h) * a;
      double delta = p.radius[i] - dot(end - point_, normal_);
      double& off = H.offset[e];
      if (delta <= 0) {
        *xi = Vec3{};
        off = 0;
        continue;
      }
      touching = true;
      if (!pushingOverlap(delta, off)) {
        *xi = Vec3{};
        continue;
      }
      Vec3 point;
      const Vec3 force = wallContact<F, D>(p, i, end, normal_, delta, motion_.velocity, pp, *xi, dt, point);
      addReaction(q, force, point, point_);
      if (rec) rec->push_back({static_cast<std::uint32_t>(i), point, force});
    }
    if (!touching) hist_.clear(i);
  };
  const std::size_t materials = mt.size();
  const PlaneView view{point_, normal_, motion_.velocity, props_.data(), props_.data() + materials,
                       props_.data() + 2 * materials, props_.data() + 3 * materials};
  WallPartial& q = sums_.parts[b];
  std::vector<WallContact>* rec = sums_.record(b);
  if (near_.valid()) {  // only the particles that can touch before the next neighbour build
    // Each holds an entry while the loop runs (made here if it had none), zeroed where it
    // does not touch, as forgetting did; the loop reads and writes them in place.
    const std::uint32_t *first = near_.begin(b), *last = near_.end(b);
    for (const std::uint32_t* it = first; it != last; ++it) hist_.at(*it);
    double* entries = reinterpret_cast<double*>(hist_.pool(b));
    static_assert(sizeof(EndHistories::Entry) == 8 * sizeof(double), "PlaneContacts reads an entry as 8 doubles");
    PlaneEnds out;
    for (const std::uint32_t* chunk = first; chunk < last; chunk += PlaneEnds::kChunk) {
      const int count = static_cast<int>(std::min<std::ptrdiff_t>(PlaneEnds::kChunk, last - chunk));
      planeContacts<F, D>(p, view, chunk, count, hist_.slots(), entries, dt, out);
      // The entries, and the forces in the order of one contact at a time: particle by
      // particle, end 0 first.
      for (int m = 0; m < count; ++m) {
        double* entry = entries + 8 * static_cast<std::size_t>(hist_.slots()[chunk[m]]);
        for (int k = 0; k < 8; ++k) entry[k] = out.entry[k][m];
        for (int e = 0; e < 2; ++e) {
          if (!out.active[e][m]) continue;
          const std::uint32_t i = chunk[m];
          const Vec3 force = out.force(e, m), t = out.torque(e, m), point = out.contactPoint(e, m);
          p.fx[i] += force.x, p.fy[i] += force.y, p.fz[i] += force.z;
          p.tx[i] += t.x, p.ty[i] += t.y, p.tz[i] += t.z;
          addReaction(q, force, point, point_);
          if (rec) rec->push_back({i, point, force});
        }
      }
    }
    return;
  }
  // Every particle: first the gap of each in the block (a loop the compiler vectorises), then
  // the few that touch, or touched last step and must forget their history.
  const std::size_t i0 = b * kReductionBlock, i1 = std::min(n, (b + 1) * kReductionBlock);
  double gaps[kReductionBlock];
  for (std::size_t i = i0; i < i1; ++i) gaps[i - i0] = gap(p, i);
  for (std::size_t i = i0; i < i1; ++i) {
    if (gaps[i - i0] >= 0) {
      hist_.clear(i);
      continue;
    }
    contacts(i, q, rec);
  }
}

void PlaneWall::advance(double dt) {
  motion_.update(force_);
  near_.wallMoved(std::abs(dot(dt * motion_.velocity, normal_)));
  work_ += dot(-force_, motion_.velocity) * dt;  // power the wall puts into the particles
  point_ += dt * motion_.velocity;
  reference_ = point_;
}

void PlaneWall::splitHistory(const Particles& p, std::size_t parent, std::size_t daughter) {
  hist_.resize(p.size());
  near_.addDaughter(parent, daughter, p.size());
  hist_.split(parent, daughter, overlap(p, parent, 0), overlap(p, daughter, 1));
}
double PlaneWall::overlap(const Particles& p, std::size_t i, int end) const {
  const Vec3 e = p.position(i) + (end == 0 ? p.half[i] : -p.half[i]) * p.axis(i);
  return p.radius[i] - dot(e - point_, normal_);
}

bool PlaneWall::blocks(const Vec3& c, const Vec3& a, double h, double R) const {
  return std::min(dot(c + h * a - point_, normal_), dot(c - h * a - point_, normal_)) < R * (1 - kTouching);
}

void PlaneWall::save(std::vector<double>& out) const { saveAnalytic(out, point_, work_, force_, motion_, hist_); }

void PlaneWall::load(const double*& in) {
  loadAnalytic(in, point_, work_, force_, motion_, hist_);
  near_.invalidate();  // the particles moved since the neighbour build the checkpoint holds
  reference_ = point_;
}

CylinderWall::CylinderWall(std::string name, int material, const Vec3& axis_point, const Vec3& axis, double radius, bool inside)
    : Wall(std::move(name), material), point_(axis_point), axis_((1.0 / norm(axis)) * axis), radius_(radius), inside_(inside) {
  reference_ = point_;
}

void CylinderWall::advance(double dt) {
  motion_.update(force_);
  const Vec3 step = dt * motion_.velocity;
  near_.wallMoved(norm(step - dot(step, axis_) * axis_));  // along its axis it stays where it was
  work_ += dot(-force_, motion_.velocity) * dt;
  point_ += dt * motion_.velocity;
  reference_ = point_;
}

// Far from the wall: the centre's distance from the axis, give or take the core's half length,
// bounds the gap from below (the gap changes no faster than the core's ends move).
double CylinderWall::gapBound(const Particles& p, std::size_t i) const {
  const Vec3 rc = p.position(i) - point_;
  const double rr = norm(rc - dot(rc, axis_) * axis_);
  return inside_ ? radius_ - (rr + p.half[i] + p.radius[i]) : rr - p.half[i] - p.radius[i] - radius_;
}

void CylinderWall::neighborsRebuilt(const Particles& p, double reach, double travel) {
  near_.refresh(p.size(), reach, travel, [&](std::size_t i) { return gapBound(p, i); });
}

void CylinderWall::block(std::size_t b) {
  withFlags(pass_.flags, [&](auto F, auto D) { blockT<F, D>(b); });
}

template <bool F, bool D>
void CylinderWall::blockT(std::size_t b) {
  Particles& p = *pass_.p;
  const MaterialTable& mt = *pass_.mt;
  const double dt = pass_.dt;
  const std::size_t n = p.size();
  const bool near = near_.valid();
  WallPartial& q = sums_.parts[b];
  std::vector<WallContact>* rec = sums_.record(b);
  // Only the particles that can touch before the next neighbour build, or all of them.
  const std::size_t i0 = b * kReductionBlock, i1 = std::min(n, (b + 1) * kReductionBlock);
  const std::uint32_t* it = near ? near_.begin(b) : nullptr;
  const std::uint32_t* last = near ? near_.end(b) : nullptr;
  for (std::size_t m = i0; near ? it != last : m < i1; ++m) {
    const std::size_t i = near ? *it++ : m;
    if (gapBound(p, i) >= 0) {
      hist_.clear(i);
      continue;
    }
    const PairProperties& pp = mt.pair(p.material[i], material_);
    const Vec3 c = p.position(i), a = p.axis(i);
    EndHistories::Entry& H = hist_.at(i);
    if (!inside_) {
      // Outside (a shaft, a roller): one contact where the core comes closest to the axis
      // line; a long stand-in segment for the line keeps the closest-point code robust.
      Vec3* xi = reinterpret_cast<Vec3*>(H.xi);
      std::fill_n(H.xi + 3, 3, 0.0);
      const SegmentPair sp = closestPoints(c, a, p.half[i], point_ + dot(c - point_, axis_) * axis_, axis_, 1e6 * radius_);
      const Vec3 rho = sp.p1 - sp.p2;
      const double r = norm(rho);
      double delta = p.radius[i] + radius_ - r;
      double& off = H.offset[0];
      if (delta <= 0 || r <= 0) {
        hist_.clear(i);  // no contact: nothing to remember
        continue;
      }
      if (!pushingOverlap(delta, off)) {
        *xi = Vec3{};
        continue;
      }
      Vec3 point;
      const Vec3 force = wallContact<F, D>(p, i, sp.p1, (1.0 / r) * rho, delta, motion_.velocity, pp, *xi, dt, point);
      addReaction(q, force, point, point_);
      if (rec) rec->push_back({static_cast<std::uint32_t>(i), point, force});
      continue;
    }
    const int ends = p.half[i] > 0 ? 2 : 1;
    bool touching = false;
    for (int e = 0; e < 2; ++e) {
      Vec3* xi = reinterpret_cast<Vec3*>(H.xi + 3 * e);
      if (e >= ends) {
        *xi = Vec3{};
        continue;
      }
      const Vec3 end = c + (e == 0 ? p.half[i] : -p.half[i]) * a;
      const Vec3 rel = end - point_;
      const Vec3 rho = rel - dot(rel, axis_) * axis_;
      const double r = norm(rho);
      double delta = p.radius[i] + r - radius_;
      double& off = H.offset[e];
      if (delta <= 0 || r <= 0) {
        *xi = Vec3{};
        off = 0;
        continue;
      }
      touching = true;
      if (!pushingOverlap(delta, off)) {
        *xi = Vec3{};
        continue;
      }
      const Vec3 normal = (-1.0 / r) * rho;  // from the wall towards the axis
      Vec3 point;
      const Vec3 force = wallContact<F, D>(p, i, end, normal, delta, motion_.velocity, pp, *xi, dt, point);
      addReaction(q, force, point, point_);
      if (rec) rec->push_back({static_cast<std::uint32_t>(i), point, force});
    }
    if (!touching) hist_.clear(i);
  }
}

void CylinderWall::splitHistory(const Particles& p, std::size_t parent, std::size_t daughter) {
  hist_.resize(p.size());
  near_.addDaughter(parent, daughter, p.size());
  hist_.split(parent, daughter, overlap(p, parent, 0), overlap(p, daughter, 1));
}
// Inside: the overlap of one end; outside: of the closest point, if that is this end of the core.
double CylinderWall::overlap(const Particles& p, std::size_t i, int end) const {
  const Vec3 c = p.position(i), a = p.axis(i);
  const double h = p.half[i];
  if (inside_) {
    const Vec3 rel = c + (end == 0 ? h : -h) * a - point_;
    return p.radius[i] + norm(rel - dot(rel, axis_) * axis_) - radius_;
  }
  const SegmentPair sp = closestPoints(c, a, h, point_ + dot(c - point_, axis_) * axis_, axis_, 1e6 * radius_);
  if (std::abs(sp.s - (end == 0 ? h : -h)) > 1e-12 * (h + p.radius[i])) return 0;  // closest elsewhere: inherited
  return p.radius[i] + radius_ - norm(sp.p1 - sp.p2);
}

bool CylinderWall::blocks(const Vec3& c, const Vec3& a, double h, double R) const {
  if (inside_) {  // the radial distance is convex along the core: its ends are the farthest
    for (const Vec3& e : {c + h * a, c - h * a}) {
      const Vec3 rel = e - point_;
      if (norm(rel - dot(rel, axis_) * axis_) > radius_ - R * (1 - kTouching)) return true;
    }
    return false;
  }
  const SegmentPair sp = closestPoints(c, a, h, point_ + dot(c - point_, axis_) * axis_, axis_, 1e6 * radius_);
  return norm(sp.p1 - sp.p2) < (radius_ + R) * (1 - kTouching);
}

void CylinderWall::save(std::vector<double>& out) const { saveAnalytic(out, point_, work_, force_, motion_, hist_); }

void CylinderWall::load(const double*& in) {
  loadAnalytic(in, point_, work_, force_, motion_, hist_);
  near_.invalidate();
  reference_ = point_;
}

}  // namespace needle::dem
