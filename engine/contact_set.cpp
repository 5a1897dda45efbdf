#include "engine/contact_set.hpp"

#include <algorithm>

#include "engine/narrow_phase.hpp"

namespace granular {

void ContactList::clear() {
  key.clear();
  a.clear();
  b.clear();
  point.clear();
  normal.clear();
  gap.clear();
  branch_shift.clear();
  rn.clear();
  rt.clear();
}

namespace {

void push(ContactList& out, ContactorId a, ContactorId b, const Vec2& shift,
          const ContactPoint& p) {
  out.key.push_back({std::min(a, b), std::max(a, b), p.feature});
  out.a.push_back(a);
  out.b.push_back(b);
  out.point.push_back(p.point);
  out.normal.push_back(p.normal);
  out.gap.push_back(p.gap);
  out.branch_shift.push_back(shift);
  out.rn.push_back(0.0);
  out.rt.push_back(0.0);
}

Capsule capsule(const ContactorTable& c, ContactorId k, const Vec2& shift) {
  return {c.centre[k] + shift, c.axis[k], c.half_length[k], c.radius[k]};
}

}  // namespace

void detect_contacts(const ContactorTable& c, const std::vector<CandidatePair>& pairs,
                     const Period& period, double alert, bool has_rcr, ContactList& out) {
  out.clear();
  ContactPoint pts[2];
  for (const CandidatePair& p : pairs) {
    const ContactorId a = p.a, b = p.b;
    int n = 0;
    Vec2 shift(0.0, 0.0);
    if (c.kind[b] == ShapeKind::Wall) {
      const WallLine wall{c.centre[b].y(), c.wall_side[b]};
      const Capsule ca = capsule(c, a, shift);
      if (!has_rcr || c.kind[a] == ShapeKind::Disk)
        n = collide_disk_wall(ca, wall, alert, pts);
      else
        n = collide_rcr_wall(ca, wall, alert, pts);
    } else {
      const double dx = c.centre[b].x() - c.centre[a].x();
      shift.x() = period.min_image(dx) - dx;
      const Capsule ca = capsule(c, a, Vec2::Zero());
      const Capsule cb = capsule(c, b, shift);
      if (!has_rcr) {
        n = collide_disk_disk(ca, cb, alert, pts);
      } else if (c.kind[a] == ShapeKind::Disk) {
        n = c.kind[b] == ShapeKind::Disk ? collide_disk_disk(ca, cb, alert, pts)
                                         : collide_disk_rcr(ca, cb, alert, pts);
      } else {
        n = collide_rcr_rcr(ca, cb, alert, pts);
      }
    }
    for (int k = 0; k < n; ++k)
      push(out, a, b, shift, pts[k]);
  }
}

std::size_t warm_start(const ContactList& previous, ContactList& current) {
  std::size_t i = 0, j = 0, carried = 0;
  const std::size_t np = previous.size(), nc = current.size();
  while (i < np && j < nc) {
    if (previous.key[i] < current.key[j]) {
      ++i;
    } else if (current.key[j] < previous.key[i]) {
      ++j;
    } else {
      current.rn[j] = previous.rn[i];
      current.rt[j] = previous.rt[i];
      ++carried;
      ++i;
      ++j;
    }
  }
  return carried;
}

}  // namespace granular
