#include "protocol/world_stress.hpp"

namespace granular {

StressState contact_stress(const World& world, const std::vector<ContactRecord>& contacts,
                           double volume) {
  StressState s;
  const ContactorTable& c = world.contactors();
  const BodyTable& bodies = world.bodies();
  auto add = [&](const Vec2& f, const Vec2& l) {
    s.xx += f.x() * l.x();
    s.xy += f.x() * l.y();
    s.yx += f.y() * l.x();
    s.yy += f.y() * l.y();
  };
  // Grains glued to a wall pass their load to it inside one rigid body, not through contacts:
  // each gets a virtual contact from its centre to the wall line carrying the force it takes
  // from the free grains, so the sum covers the whole height between the wall lines.
  auto is_glued = [&](ContactorId k) {
    return c.kind[k] != ShapeKind::Wall && bodies.has_wall[c.body[k]];
  };
  bool glued = false;
  for (ContactorId k = 0; k < c.size() && !glued; ++k)
    glued = is_glued(k);
  // Scratch kept between calls: the shear protocol measures every step.
  thread_local std::vector<Vec2> carried;
  thread_local std::vector<double> level;
  if (glued) {
    carried.assign(c.size(), Vec2::Zero());
    level.assign(bodies.size(), 0.0);
    for (ContactorId k = 0; k < c.size(); ++k)
      if (c.kind[k] == ShapeKind::Wall) level[c.body[k]] = c.centre[k].y();
  }
  for (const ContactRecord& r : contacts) {
    const Vec2 f = r.fn * r.normal + r.ft * perp(r.normal);
    const Vec2 l = c.kind[r.b] == ShapeKind::Wall ? Vec2(r.point - c.centre[r.a]) : r.branch;
    add(f, l);
    if (glued) {
      if (is_glued(r.a)) carried[r.a] -= f;
      if (is_glued(r.b)) carried[r.b] += f;
    }
  }
  if (glued) {
    for (ContactorId k = 0; k < c.size(); ++k) {
      if (!is_glued(k)) continue;
      add(carried[k], Vec2(0.0, level[c.body[k]] - c.centre[k].y()));
    }
  }
  s.xx /= volume;
  s.xy /= volume;
  s.yx /= volume;
  s.yy /= volume;
  stress_invariants(s);
  return s;
}

}  // namespace granular
