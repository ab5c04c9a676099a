// Particle–particle contact forces over the neighbour list: one pass computes each pair's
// force and torques into per-pair slots (in parallel, no shared writes), a second sums each
// particle's pairs in list order. The sum order does not depend on the thread count, so the
// results are bit-identical for any number of threads.
#pragma once
#include <vector>

#include "dem/contact/Materials.hpp"
#include "dem/neighbor/NeighborList.hpp"

namespace needle::dem {

// Which kernel a scene needs, chosen once: spheres only (one contact, no segment algebra) or
// spherocylinders; friction and damping on or off (template flags, no branch per pair).
struct PairKernel {
  bool spheres = true, friction = true, damping = true;
  // Record every contact's point and force per pair and slot (NeighborList::contacts_), for the
  // internal loads of breakage, and per particle the measures its first stress bound needs
  // (contactLoads); off (and so free) unless breakage is on.
  bool record = false;
  // Computes the pair forces and adds each particle's sum to p.f and p.t; returns the number
  // of touching pairs. With one thread the sums are formed as the pairs are visited; with more,
  // pairs are stored and summed per particle afterwards: the same order either way, so the
  // results are bit-identical for any number of threads.
  std::size_t apply(Particles& p, NeighborList& nl, const MaterialTable& mt, double dt) const;

  // From the last apply(): each particle's pair force and torque about its centre (particles × 6).
  const std::vector<double>& pairSums() const { return sums_; }
  // With `record`, from the last apply (capsule kernel): per particle Σ|F_c| and Σ|F_c| |z_c|
  // over its pair contacts, z_c the contact's axial coordinate from its centre (particles × 2).
  const std::vector<double>& contactLoads() const { return loads_; }

 private:
  mutable std::vector<double> sums_;   // particles × 6: each particle's pair force and torque
  mutable std::vector<double> loads_;  // particles × 2 (recording only)
};

// The blend between the single closest-point contact and the two end contacts of nearly
// parallel rods: 1 below 2°, 0 above 6°, smooth between (exposed for the continuity test).
double parallelBlend(double sin_angle);

}  // namespace needle::dem
