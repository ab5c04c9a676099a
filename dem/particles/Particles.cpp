// See Particles.hpp.
#include "dem/particles/Particles.hpp"

#include <stdexcept>

#include <numbers>

namespace needle::dem {

CapsuleMass capsuleMass(double R, double L, double rho) {
  const double pi = std::numbers::pi, l = L - 2 * R;
  const double mc = rho * pi * R * R * l, mh = rho * 2.0 / 3.0 * pi * R * R * R;
  CapsuleMass m;
  m.volume = pi * R * R * l + 4.0 / 3.0 * pi * R * R * R;
  m.mass = mc + 2 * mh;
  m.axial = mc * R * R / 2 + 2 * (2.0 / 5.0) * mh * R * R;
  m.transverse = mc * (l * l / 12 + R * R / 4) + 2 * mh * (2 * R * R / 5 + l * l / 4 + 3 * l * R / 8);
  return m;
}

std::size_t Particles::add(long long pid, int mat, double R, double L, double rho, const Vec3& c, const Quat& q) {
  const CapsuleMass m = capsuleMass(R, L, rho);
  for (auto* v : doubleColumnsOf(*this))
    v->push_back(0.0);
  id.push_back(pid);
  material.push_back(mat);
  parent_id.push_back(0);
  generation.push_back(0);
  const std::size_t i = size() - 1;
  x[i] = c.x;
  y[i] = c.y;
  z[i] = c.z;
  radius[i] = R;
  length[i] = L;
  half[i] = 0.5 * (L - 2 * R);
  mass[i] = m.mass;
  // A sphere's two moments are equal in exact arithmetic; make them so in floating point.
  inv_transverse[i] = 1.0 / m.transverse;
  inv_axial[i] = half[i] == 0 ? inv_transverse[i] : 1.0 / m.axial;
  setOrientation(i, q);
  return i;
}

void Particles::removeLast() {
  for (auto* v : doubleColumnsOf(*this))
    v->pop_back();
  id.pop_back();
  material.pop_back();
  parent_id.pop_back();
  generation.pop_back();
}

namespace {
template <class Column>
void gather(Column& c, const std::vector<std::uint32_t>& order, Column& scratch) {
  scratch.resize(c.size());
  for (std::size_t i = 0; i < order.size(); ++i) scratch[i] = c[order[i]];
  c.swap(scratch);
}
}  // namespace

void Particles::permute(const std::vector<std::uint32_t>& order) {
  if (order.size() != size()) throw std::logic_error("Particles::permute: the order does not list every particle");
  ParticleColumn<double> scratch;
  for (auto* v : doubleColumnsOf(*this)) gather(*v, order, scratch);
  ParticleColumn<long long> wide;
  gather(id, order, wide);
  gather(parent_id, order, wide);
  ParticleColumn<std::int32_t> narrow;
  gather(material, order, narrow);
  gather(generation, order, narrow);
}

void Particles::setOrientation(std::size_t i, const Quat& q0) {
  const Quat q = normalized(q0);
  qw[i] = q.w;
  qx[i] = q.x;
  qy[i] = q.y;
  qz[i] = q.z;
  const Vec3 a = axisOf(q);
  ax[i] = a.x;
  ay[i] = a.y;
  az[i] = a.z;
}

void Particles::turn(std::size_t i, double dt) {
  setOrientation(i, rotateBy(orientation(i), dt * omega(i)));
  updateOmega(i);
}

void Particles::setOmega(std::size_t i, const Vec3& w) {
  const Vec3 a = axis(i);
  const double It = 1.0 / inv_transverse[i], Ia = 1.0 / inv_axial[i];
  const Vec3 L = It * w + (Ia - It) * dot(a, w) * a;
  Lx[i] = L.x;
  Ly[i] = L.y;
  Lz[i] = L.z;
  wx[i] = w.x;
  wy[i] = w.y;
  wz[i] = w.z;
}

double Particles::kineticEnergy(std::size_t i) const {
  return 0.5 * mass[i] * (vx[i] * vx[i] + vy[i] * vy[i] + vz[i] * vz[i]) +
         0.5 * (wx[i] * Lx[i] + wy[i] * Ly[i] + wz[i] * Lz[i]);
}

void Particles::save(ArchiveWriter& a) const {
  for (const auto* v : doubleColumnsOf(*this))
    a.put(*v);
  a.put(id);
  a.put(material);
  a.put(parent_id);
  a.put(generation);
}

void Particles::load(ArchiveReader& a) {
  for (auto* v : doubleColumnsOf(*this))
    a.get(*v);
  a.get(id);
  a.get(material);
  a.get(parent_id);
  a.get(generation);
}

bool Particles::allSpheres() const {
  for (double h : half)
    if (h != 0.0) return false;
  return true;
}

}  // namespace needle::dem
