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
  // internal loads of breakage; off (and so free) unless breakage is on.
  bool record = false;
  // Computes the pair forces and adds each particle's sum to p.f and p.t; returns the number
  // of touching pairs. With one thread the sums are formed as the pairs are visited; with more,
  // pairs are stored and summed per particle afterwards: the same order either way, so the
  // results are bit-identical for any number of threads.
  std::size_t apply(Particles& p, NeighborList& nl, const MaterialTable& mt, double dt) const;

 private:
  mutable std::vector<double> sums_;  // particles × 6: each particle's pair force and torque
};

// The blend between the single closest-point contact and the two end contacts of nearly
// parallel rods: 1 below 2°, 0 above 6°, smooth between (exposed for the continuity test).
double parallelBlend(double sin_angle);

}  // namespace needle::dem
