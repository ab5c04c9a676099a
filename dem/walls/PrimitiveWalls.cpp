// See PrimitiveWalls.hpp.
#include "dem/sim/Parallel.hpp"
#include "dem/walls/PrimitiveWalls.hpp"

#include <algorithm>
#include <array>

#include "dem/walls/WallContactLaw.hpp"

namespace needle::dem {

namespace {
using Partial = std::array<double, 7>;  // force, torque about the reference, contacts

void finish(const std::vector<Partial>& parts, Vec3& force, Vec3& torque, std::size_t& contacts) {
  Partial s{};
  for (const auto& q : parts)
    for (int d = 0; d < 7; ++d) s[d] += q[d];
  force = {s[0], s[1], s[2]};
  torque = {s[3], s[4], s[5]};
  contacts = static_cast<std::size_t>(s[6]);
}

void addReaction(Partial& q, const Vec3& F, const Vec3& point, const Vec3& reference) {
  // The wall feels −F at the contact point.
  const Vec3 t = cross(point - reference, -F);
  q[0] -= F.x;
  q[1] -= F.y;
  q[2] -= F.z;
  q[3] += t.x;
  q[4] += t.y;
  q[5] += t.z;
  q[6] += 1;
}
}  // namespace

PlaneWall::PlaneWall(std::string name, int material, const Vec3& point, const Vec3& normal)
    : Wall(std::move(name), material), point_(point), normal_((1.0 / norm(normal)) * normal) {
  reference_ = point_;
}

void PlaneWall::setServo(double target_force, double max_speed) {
  servo_ = true;
  target_ = target_force;
  max_speed_ = max_speed;
}

template <bool F, bool D>
std::size_t PlaneWall::applyT(Particles& p, const MaterialTable& mt, double dt, std::vector<WallContact>* record) {
  const std::size_t n = p.size(), blocks = (n + kReductionBlock - 1) / kReductionBlock;
  std::vector<Partial> parts(blocks, Partial{});
  std::vector<std::vector<WallContact>> recs(record ? blocks : 0);
#pragma omp parallel for schedule(static) if (runParallel(n))
  for (std::size_t b = 0; b < blocks; ++b) {
    Partial& q = parts[b];
    // First the gap of every particle of the block (a loop the compiler vectorises), then the
    // few that touch, or touched last step and must forget their history.
    const std::size_t i0 = b * kReductionBlock, i1 = std::min(n, (b + 1) * kReductionBlock);
    double gap[kReductionBlock];
    const double* X = p.x.data() + i0;
    const double* Y = p.y.data() + i0;
    const double* Z = p.z.data() + i0;
    const double* H = p.half.data() + i0;
    const double* AX = p.ax.data() + i0;
    const double* AY = p.ay.data() + i0;
    const double* AZ = p.az.data() + i0;
    const double* RR = p.radius.data() + i0;
    for (std::size_t m = 0; m < i1 - i0; ++m) {
      const double dc = (X[m] - point_.x) * normal_.x + (Y[m] - point_.y) * normal_.y + (Z[m] - point_.z) * normal_.z;
      const double an = H[m] * std::abs(AX[m] * normal_.x + AY[m] * normal_.y + AZ[m] * normal_.z);
      gap[m] = dc - an - RR[m];
    }
    for (std::size_t i = i0; i < i1; ++i) {
      const double h = p.half[i];
      if (gap[i - i0] >= 0) {
        if (touching_[i]) {
          std::fill_n(&xi_[6 * i], 6, 0.0);
          touching_[i] = 0;
        }
        continue;
      }
      const PairProperties& pp = mt.pair(p.material[i], material_);
      const Vec3 c = p.position(i), a = p.axis(i);
      const int ends = h > 0 ? 2 : 1;
      touching_[i] = 0;
      for (int e = 0; e < 2; ++e) {
        Vec3* xi = reinterpret_cast<Vec3*>(&xi_[6 * i + 3 * e]);
        if (e >= ends) {
          *xi = Vec3{};
          continue;
        }
        const Vec3 end = c + (e == 0 ? h : -h) * a;
        const double delta = p.radius[i] - dot(end - point_, normal_);
        if (delta <= 0) {
          *xi = Vec3{};
          continue;
        }
        touching_[i] = 1;
        Vec3 point;
        const Vec3 force = wallContact<F, D>(p, i, end, normal_, delta, velocity_, pp, *xi, dt, point);
        addReaction(q, force, point, point_);
        if (record) recs[b].push_back({static_cast<std::uint32_t>(i), point, force});
      }
    }
  }
  std::size_t contacts = 0;
  finish(parts, force_, torque_, contacts);
  if (record)
    for (auto& r : recs) record->insert(record->end(), r.begin(), r.end());
  return contacts;
}

std::size_t PlaneWall::apply(Particles& p, const MaterialTable& mt, ContactFlags f, double dt,
                             std::vector<WallContact>* record) {
  if (f.friction) return f.damping ? applyT<true, true>(p, mt, dt, record) : applyT<true, false>(p, mt, dt, record);
  return f.damping ? applyT<false, true>(p, mt, dt, record) : applyT<false, false>(p, mt, dt, record);
}

void PlaneWall::advance(double dt) {
  if (servo_) {
    const double pressing = -dot(force_, normal_);  // the particles push the wall back along −n
    const double u = max_speed_ * std::clamp((target_ - pressing) / target_, -1.0, 1.0);
    velocity_ = u * normal_;
  }
  work_ += dot(-force_, velocity_) * dt;  // power the wall puts into the particles
  point_ += dt * velocity_;
  reference_ = point_;
}

void PlaneWall::copyHistory(std::size_t from, std::size_t to, int ef, int et) {
  std::copy_n(&xi_[6 * from + 3 * ef], 3, &xi_[6 * to + 3 * et]);
  touching_[to] = 1;
}
void PlaneWall::clearHistory(std::size_t i) {
  std::fill_n(&xi_[6 * i], 6, 0.0);
  touching_[i] = 0;
}

void PlaneWall::save(std::vector<double>& out) const {
  for (double v : {point_.x, point_.y, point_.z, velocity_.x, velocity_.y, velocity_.z, servo_ ? 1.0 : 0.0, target_,
                   max_speed_, work_, force_.x, force_.y, force_.z})
    out.push_back(v);
  out.push_back(static_cast<double>(xi_.size()));
  out.insert(out.end(), xi_.begin(), xi_.end());
}

void PlaneWall::load(const double*& in) {
  point_ = {in[0], in[1], in[2]};
  velocity_ = {in[3], in[4], in[5]};
  servo_ = in[6] != 0;
  target_ = in[7];
  max_speed_ = in[8];
  work_ = in[9];
  force_ = {in[10], in[11], in[12]};
  reference_ = point_;
  in += 13;
  const auto n = static_cast<std::size_t>(*in++);
  xi_.assign(in, in + n);
  in += n;
  touching_.assign(xi_.size() / 6, 1);  // clears stale histories on the first step
}

CylinderWall::CylinderWall(std::string name, int material, const Vec3& axis_point, const Vec3& axis, double radius)
    : Wall(std::move(name), material), point_(axis_point), axis_((1.0 / norm(axis)) * axis), radius_(radius) {
  reference_ = point_;
}

template <bool F, bool D>
std::size_t CylinderWall::applyT(Particles& p, const MaterialTable& mt, double dt, std::vector<WallContact>* record) {
  const std::size_t n = p.size(), blocks = (n + kReductionBlock - 1) / kReductionBlock;
  std::vector<Partial> parts(blocks, Partial{});
  std::vector<std::vector<WallContact>> recs(record ? blocks : 0);
#pragma omp parallel for schedule(static) if (runParallel(n))
  for (std::size_t b = 0; b < blocks; ++b) {
    Partial& q = parts[b];
    for (std::size_t i = b * kReductionBlock; i < std::min(n, (b + 1) * kReductionBlock); ++i) {
      // Far from the wall: the centre's distance from the axis plus the core's half length.
      const Vec3 rc = p.position(i) - point_;
      const Vec3 rho_c = rc - dot(rc, axis_) * axis_;
      if (norm(rho_c) + p.half[i] + p.radius[i] <= radius_) {
        if (touching_[i]) {
          std::fill_n(&xi_[6 * i], 6, 0.0);
          touching_[i] = 0;
        }
        continue;
      }
      touching_[i] = 1;
      const PairProperties& pp = mt.pair(p.material[i], material_);
      const Vec3 c = p.position(i), a = p.axis(i);
      const int ends = p.half[i] > 0 ? 2 : 1;
      for (int e = 0; e < 2; ++e) {
        Vec3* xi = reinterpret_cast<Vec3*>(&xi_[6 * i + 3 * e]);
        if (e >= ends) {
          *xi = Vec3{};
          continue;
        }
        const Vec3 end = c + (e == 0 ? p.half[i] : -p.half[i]) * a;
        const Vec3 rel = end - point_;
        const Vec3 rho = rel - dot(rel, axis_) * axis_;
        const double r = norm(rho);
        const double delta = p.radius[i] + r - radius_;
        if (delta <= 0 || r <= 0) {
          *xi = Vec3{};
          continue;
        }
        const Vec3 normal = (-1.0 / r) * rho;  // from the wall towards the axis
        Vec3 point;
        const Vec3 force = wallContact<F, D>(p, i, end, normal, delta, Vec3{}, pp, *xi, dt, point);
        addReaction(q, force, point, point_);
        if (record) recs[b].push_back({static_cast<std::uint32_t>(i), point, force});
      }
    }
  }
  std::size_t contacts = 0;
  finish(parts, force_, torque_, contacts);
  if (record)
    for (auto& r : recs) record->insert(record->end(), r.begin(), r.end());
  return contacts;
}

std::size_t CylinderWall::apply(Particles& p, const MaterialTable& mt, ContactFlags f, double dt,
                                std::vector<WallContact>* record) {
  if (f.friction) return f.damping ? applyT<true, true>(p, mt, dt, record) : applyT<true, false>(p, mt, dt, record);
  return f.damping ? applyT<false, true>(p, mt, dt, record) : applyT<false, false>(p, mt, dt, record);
}

void CylinderWall::copyHistory(std::size_t from, std::size_t to, int ef, int et) {
  std::copy_n(&xi_[6 * from + 3 * ef], 3, &xi_[6 * to + 3 * et]);
  touching_[to] = 1;
}
void CylinderWall::clearHistory(std::size_t i) {
  std::fill_n(&xi_[6 * i], 6, 0.0);
  touching_[i] = 0;
}

void CylinderWall::save(std::vector<double>& out) const {
  out.push_back(static_cast<double>(xi_.size()));
  out.insert(out.end(), xi_.begin(), xi_.end());
}

void CylinderWall::load(const double*& in) {
  const auto n = static_cast<std::size_t>(*in++);
  xi_.assign(in, in + n);
  in += n;
  touching_.assign(xi_.size() / 6, 1);
}

}  // namespace needle::dem
