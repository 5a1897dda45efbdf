#include "analysis/frame_stress.hpp"

#include <cmath>

#include "geometry/shape.hpp"

namespace granular {

StressState stress_state(const Tensor2& sum, double volume) {
  StressState s;
  s.xx = sum.xx / volume;
  s.xy = sum.xy / volume;
  s.yx = sum.yx / volume;
  s.yy = sum.yy / volume;
  stress_invariants(s);
  return s;
}

double deviator_along(const Tensor2& s, double major_angle) {
  const double sym = 0.5 * (s.xy + s.yx);
  return 0.5 * (s.xx - s.yy) * std::cos(2.0 * major_angle) + sym * std::sin(2.0 * major_angle);
}

double grain_area(const Frame& frame, std::size_t i) {
  return rcr_area(frame.diameter[i], frame.lambda[i]);
}

double solid_fraction(const Frame& frame) {
  double area = 0.0;
  for (std::size_t i = 0; i < frame.grains(); ++i)
    area += grain_area(frame, i);
  return area / frame.volume();
}

void virtual_contacts(const Frame& frame, std::vector<Vec2>& carried,
                      std::vector<VirtualContact>& out) {
  out.clear();
  const std::size_t n = frame.grains();
  bool any = false;
  for (std::size_t i = 0; i < n && !any; ++i)
    any = frame.glued[i] != 0;
  if (!any) return;
  // The same accumulation as protocol/world_stress.cpp, in the same order, so the sums agree to the
  // last bits on a captured frame: -f on a, +f on b for every point touching a glued grain.
  carried.assign(n, Vec2::Zero());
  for (const FrameContact& c : frame.contacts) {
    const Vec2 f = c.force();
    if (frame.glued[c.a] != 0) carried[c.a] -= f;
    if (c.b >= 0 && frame.glued[c.b] != 0) carried[c.b] += f;
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (frame.glued[i] == 0) continue;
    VirtualContact v;
    v.grain = static_cast<std::int32_t>(i);
    v.wall = frame.glued[i];
    v.force = carried[i];
    const double level = v.wall < 0 ? frame.bottom_level : frame.top_level;
    v.branch = Vec2(0.0, level - frame.position[i].y());
    out.push_back(v);
  }
}

Tensor2 contact_sum(const Frame& frame, const std::vector<VirtualContact>& virtuals) {
  Tensor2 t;
  for (const FrameContact& c : frame.contacts)
    t.add_outer(c.force(), c.branch);
  for (const VirtualContact& v : virtuals)
    t.add_outer(v.force, v.branch);
  return t;
}

StressState frame_stress(const Frame& frame) {
  thread_local std::vector<Vec2> carried;
  thread_local std::vector<VirtualContact> virtuals;
  virtual_contacts(frame, carried, virtuals);
  return stress_state(contact_sum(frame, virtuals), frame.volume());
}

void grain_moments(const Frame& frame, const std::vector<VirtualContact>& virtuals,
                   std::vector<Tensor2>& out) {
  out.assign(frame.grains(), Tensor2{});
  const Period period = frame.period();
  for (const FrameContact& c : frame.contacts) {
    const Vec2 f = c.force();
    const Vec2& xa = frame.position[c.a];
    // The point relative to a: the branch of a wall contact is exactly that; for two grains
    // the point's minimum image (it may have been stored on either side of the boundary).
    const Vec2 ra = c.with_wall()
                        ? c.branch
                        : Vec2(period.min_image(c.point.x() - xa.x()), c.point.y() - xa.y());
    // a receives -f at x_c: - (-f) (x) r_a.
    out[c.a].add_outer(f, ra);
    if (!c.with_wall()) {
      // b receives +f at x_c, and x_c - x_b = r_a - l (l the minimum-image branch a -> b).
      out[c.b].add_outer(-f, Vec2(ra - c.branch));
    }
  }
  // The glued grain receives -force from its wall at the foot of its virtual branch.
  for (const VirtualContact& v : virtuals)
    out[v.grain].add_outer(v.force, v.branch);
}

StressState particle_stress(const Frame& frame) {
  thread_local std::vector<Vec2> carried;
  thread_local std::vector<VirtualContact> virtuals;
  thread_local std::vector<Tensor2> moments;
  virtual_contacts(frame, carried, virtuals);
  grain_moments(frame, virtuals, moments);
  Tensor2 sum;
  for (const Tensor2& m : moments)
    sum += m;
  return stress_state(sum, frame.volume());
}

}  // namespace granular
