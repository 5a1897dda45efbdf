// Solid fraction and stress of a Frame (docs/analysis.md, "Stress").
//
//   nu = (sum of grain areas) / V,   A = pi d^2/4 + (lambda - 1) d^2,   V = L (top - bottom)
//   sigma_ij = (1/V) sum_c f_i^c l_j^c
//
// over every contact point c of the frame (f the force on b, l the branch vector: centre to
// centre for two grains, centre to contact point for a wall line), plus one virtual contact per
// grain glued to a wall: from its centre straight to the wall line, carrying the force the grain
// takes from its contacts. protocol/world_stress.cpp sums the same terms on a live World, so on a
// captured frame frame_stress() equals contact_stress() to round-off.
//
// The particle-based form sums, over the grains, the moment of the forces each grain receives
// about its own centre, M_p = - sum_{c in p} f^{c->p} (x) (x_c - x_p) (minus: compression
// positive). Per contact the two grains' shares add up to f (x) l whatever the forces, so the
// two forms agree to round-off on any frame; what needs equilibrium is that M_p does not depend
// on the reference point (force balance) and is symmetric (torque balance).
#pragma once

#include <vector>

#include "analysis/frame.hpp"
#include "analysis/stress_state.hpp"
#include "geometry/vec2.hpp"

namespace granular {

// A plain 2x2 tensor, sigma_ij = (i, j) with i the force component, j the branch component.
struct Tensor2 {
  double xx = 0.0, xy = 0.0, yx = 0.0, yy = 0.0;
  void add_outer(const Vec2& f, const Vec2& l) {
    xx += f.x() * l.x();
    xy += f.x() * l.y();
    yx += f.y() * l.x();
    yy += f.y() * l.y();
  }
  Tensor2& operator+=(const Tensor2& o) {
    xx += o.xx;
    xy += o.xy;
    yx += o.yx;
    yy += o.yy;
    return *this;
  }
};

// The invariants (p, q, major direction) of sum / volume.
StressState stress_state(const Tensor2& sum, double volume);

// q of `s` measured in the principal frame of `reference` (whose major direction is
// reference.major_angle): 1/2 (s'_11 - s'_22) with the symmetric part of s. Linear in s, so the
// parts of a stress measured this way add up to the reference's own q.
double deviator_along(const Tensor2& s, double major_angle);

// Area of grain i (pi d^2/4 + (lambda - 1) d^2, geometry/shape.hpp rcr_area).
double grain_area(const Frame& frame, std::size_t i);
// nu = sum of grain areas / frame.volume(), glued grains included (they lie between the walls).
double solid_fraction(const Frame& frame);

// The virtual contact of a grain glued to a wall: the force it passes to the wall (the sum of
// the forces it receives from its contacts) and the branch from its centre to the wall line.
struct VirtualContact {
  std::int32_t grain = 0;
  std::int8_t wall = 0;  // -1 bottom, +1 top (Frame::glued)
  Vec2 force = Vec2::Zero();
  Vec2 branch = Vec2::Zero();
  // The normal force it carries into the wall (> 0 when the grain is pressed onto it).
  double fn() const { return wall < 0 ? -force.y() : force.y(); }
};

// The virtual contacts of the frame's glued grains, in grain order (empty when none is glued).
// `carried` is scratch (one entry per grain), reused between calls.
void virtual_contacts(const Frame& frame, std::vector<Vec2>& carried,
                      std::vector<VirtualContact>& out);

// sigma from the contact sum (points, wall contacts, virtual contacts) over V = frame.volume().
StressState frame_stress(const Frame& frame);
Tensor2 contact_sum(const Frame& frame, const std::vector<VirtualContact>& virtuals);

// M_p of every grain (unnormalised: divide by V for its share of sigma), virtual contacts
// included. Contact points are taken relative to each grain with the minimum image, so a grain
// across the periodic boundary from the point is handled.
void grain_moments(const Frame& frame, const std::vector<VirtualContact>& virtuals,
                   std::vector<Tensor2>& out);
// sigma = (1/V) sum_p M_p.
StressState particle_stress(const Frame& frame);

}  // namespace granular
