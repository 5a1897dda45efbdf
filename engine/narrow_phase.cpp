#include "engine/narrow_phase.hpp"

#include <algorithm>
#include <cmath>

namespace granular {

namespace {

// Below this distance between two core points (relative to the radius sum) the direction
// between them is rounding noise, so a fixed geometric normal is used instead.
constexpr double kDegenerateRel = 1e-12;

// The crossing test compares centre offsets with h * |sin angle|. For (nearly) parallel cores
// both sides are rounding noise, about 1e-16 of the pair's size, and collinear cores lying end
// to end and apart could pass it; so below this |sin| the test is skipped and the end-point
// distances decide. A real crossing that slips through reports a core distance of at most
// h * 1e-8 instead of a penetration of the same order: nothing next to the overlap of rA + rB
// that such a pair has.
constexpr double kCrossingMinSin = 1e-8;

inline double sign_or_plus(double x) {
  return x < 0.0 ? -1.0 : 1.0;
}

// Point of the core segment (centre c, unit axis u, half-length h) closest to p.
inline Vec2 closest_on_core(const Vec2& c, const Vec2& u, double h, const Vec2& p) {
  const double t = std::clamp((p - c).dot(u), -h, h);
  return c + t * u;
}

// Writes the point for core points pa (on A) and pb (on B) a distance `dist` apart along the
// unit normal n: the surface points are pa + ra n and pb - rb n.
inline void emit(const Vec2& pa, const Vec2& pb, const Vec2& n, double dist, double ra, double rb,
                 std::uint8_t feature, ContactPoint& out) {
  out.point = 0.5 * (pa + pb) + (0.5 * (ra - rb)) * n;
  out.normal = n;
  out.gap = dist - ra - rb;
  out.feature = feature;
}

// One point per core end of an RCR (or one for a disk, at its centre) against a wall.
inline void emit_wall(const Vec2& core, double radius, const WallLine& w, double gap,
                      std::uint8_t feature, ContactPoint& out) {
  const double side = w.side > 0 ? 1.0 : -1.0;
  // Half-way between the particle's lowest (side +1) surface point and the wall line.
  out.point = Vec2(core.x(), core.y() - side * (radius + 0.5 * gap));
  out.normal = Vec2(0.0, -side);
  out.gap = gap;
  out.feature = feature;
}

// The two-point contact of near-parallel RCRs; returns 2 with out filled, or 0 when the rule
// does not apply (then out may hold scratch values and the single-point path overwrites it).
inline int two_point(const Capsule& a, const Capsule& b, const Vec2& w, double wa, double alert,
                     ContactPoint out[2]) {
  // Projection of B's core on A's axis, as parameters along A's core.
  const double mid = w.dot(a.axis);
  const double ext = b.half_length * std::abs(b.axis.dot(a.axis));
  const double s[2] = {std::max(-a.half_length, mid - ext), std::min(a.half_length, mid + ext)};
  if (s[1] - s[0] <= kTwoPointMinOverlap * std::min(a.radius, b.radius)) return 0;

  const double rsum = a.radius + b.radius;
  for (int k = 0; k < 2; ++k) {
    const Vec2 pa = a.centre + s[k] * a.axis;
    const Vec2 pb = closest_on_core(b.centre, b.axis, b.half_length, pa);
    const Vec2 d = pb - pa;
    const double dist = d.norm();
    if (dist - rsum >= alert) return 0;
    // Cores touching at this end: A's side facing B's centre, the direction in which B
    // would be pushed.
    const Vec2 n = dist > kDegenerateRel * rsum ? Vec2(d / dist) : sign_or_plus(wa) * perp(a.axis);
    emit(pa, pb, n, dist, a.radius, b.radius, static_cast<std::uint8_t>(k + 1), out[k]);
  }
  return 2;
}

}  // namespace

int collide_disk_disk(const Capsule& a, const Capsule& b, double alert, ContactPoint out[2]) {
  const Vec2 d = b.centre - a.centre;
  const double rsum = a.radius + b.radius;
  const double reach = rsum + alert;
  const double d2 = d.squaredNorm();
  if (reach <= 0.0 || d2 >= reach * reach) return 0;
  const double dist = std::sqrt(d2);
  const Vec2 n = dist > kDegenerateRel * rsum ? Vec2(d / dist) : Vec2(1.0, 0.0);
  emit(a.centre, b.centre, n, dist, a.radius, b.radius, 0, out[0]);
  return 1;
}

int collide_disk_rcr(const Capsule& a, const Capsule& b, double alert, ContactPoint out[2]) {
  const Vec2 pb = closest_on_core(b.centre, b.axis, b.half_length, a.centre);
  const Vec2 d = pb - a.centre;
  const double rsum = a.radius + b.radius;
  const double reach = rsum + alert;
  const double d2 = d.squaredNorm();
  if (reach <= 0.0 || d2 >= reach * reach) return 0;
  const double dist = std::sqrt(d2);
  // Disk centre on B's core: every direction across the core is as good; B's +perp side is
  // an arbitrary but fixed pick.
  const Vec2 n = dist > kDegenerateRel * rsum ? Vec2(d / dist) : perp(b.axis);
  emit(a.centre, pb, n, dist, a.radius, b.radius, 0, out[0]);
  return 1;
}

int collide_rcr_rcr(const Capsule& a, const Capsule& b, double alert, ContactPoint out[2]) {
  const Vec2 w = b.centre - a.centre;
  const double rsum = a.radius + b.radius;
  const double reach = rsum + alert;
  if (reach <= 0.0) return 0;
  // Bounding circles apart by the alert: no contact, and the end-point distances are skipped.
  const double bound = a.half_length + b.half_length + reach;
  if (w.squaredNorm() >= bound * bound) return 0;

  const double c = cross(a.axis, b.axis);
  const double wa = cross(a.axis, w);  // height of B's centre over A's line, along perp(A)
  if (std::abs(c) <= kParallelSin && two_point(a, b, w, wa, alert, out) == 2) return 2;

  const double wb = cross(b.axis, w);  // -(A's centre above B's core line)
  const double abs_c = std::abs(c);
  // The cores cross iff each one's end points lie on both sides of the other's line; B's end
  // points sit at wa +- hB*c above A's line, A's at -wb -+ hA*c above B's line.
  if (abs_c > kCrossingMinSin && std::abs(wa) <= b.half_length * abs_c &&
      std::abs(wb) <= a.half_length * abs_c) {
    // Crossing cores have core distance 0, so the gap reports -(rA + rB) minus the
    // penetration depth of the cores: the shortest translation of B that separates them. The
    // set of translations that keep them crossed is the parallelogram A - B, whose edges lie
    // at the distances of B's end points from A's line and of A's end points from B's line;
    // the depth is the smallest of those, taken at the end point of either core nearer the
    // other's line, and the normal is the direction B moves. This is continuous with the
    // touching configurations on either side of the crossing.
    const double depth_b = b.half_length * abs_c - std::abs(wa);
    const double depth_a = a.half_length * abs_c - std::abs(wb);
    const double sc = sign_or_plus(c);
    Vec2 pa, pb, n;
    if (depth_b <= depth_a) {
      // B's end nearer A's line, and its foot on A's core.
      const double sw = sign_or_plus(wa);
      pb = b.centre - (sw * sc * b.half_length) * b.axis;
      n = sw * perp(a.axis);
      pa = pb + depth_b * n;
    } else {
      const double sw = sign_or_plus(wb);
      pa = a.centre - (sw * sc * a.half_length) * a.axis;
      n = sw * perp(b.axis);
      pb = pa - depth_a * n;
    }
    emit(pa, pb, n, -std::min(depth_a, depth_b), a.radius, b.radius, 0, out[0]);
    return 1;  // gap <= -(rA + rB) < alert, as reach > 0
  }

  // Apart (in 2D two disjoint segments are closest at an end point of one of them), or
  // touching, or parallel: the best of the four end-point-to-segment distances.
  const Vec2 ea[2] = {a.centre - a.half_length * a.axis, a.centre + a.half_length * a.axis};
  const Vec2 eb[2] = {b.centre - b.half_length * b.axis, b.centre + b.half_length * b.axis};
  Vec2 pa = ea[0];
  Vec2 pb = closest_on_core(b.centre, b.axis, b.half_length, pa);
  double best = (pb - pa).squaredNorm();
  {
    const Vec2 q = closest_on_core(b.centre, b.axis, b.half_length, ea[1]);
    const double d2 = (q - ea[1]).squaredNorm();
    if (d2 < best) {
      best = d2;
      pa = ea[1];
      pb = q;
    }
  }
  for (const Vec2& e : eb) {
    const Vec2 q = closest_on_core(a.centre, a.axis, a.half_length, e);
    const double d2 = (e - q).squaredNorm();
    if (d2 < best) {
      best = d2;
      pa = q;
      pb = e;
    }
  }
  if (best >= reach * reach) return 0;
  const double dist = std::sqrt(best);
  // Cores touching (or collinear and overlapping): push B out across A's core, towards the
  // side that holds B's centre.
  const Vec2 n =
      dist > kDegenerateRel * rsum ? Vec2((pb - pa) / dist) : sign_or_plus(wa) * perp(a.axis);
  emit(pa, pb, n, dist, a.radius, b.radius, 0, out[0]);
  return 1;
}

int collide_disk_wall(const Capsule& a, const WallLine& w, double alert, ContactPoint out[2]) {
  const double gap = (w.side > 0 ? 1.0 : -1.0) * (a.centre.y() - w.level) - a.radius;
  if (gap >= alert) return 0;
  emit_wall(a.centre, a.radius, w, gap, 0, out[0]);
  return 1;
}

// Meant for h > 0: a disk sent here would get two coincident points, counting its contact twice.
int collide_rcr_wall(const Capsule& a, const WallLine& w, double alert, ContactPoint out[2]) {
  const double side = w.side > 0 ? 1.0 : -1.0;
  const double height = side * (a.centre.y() - w.level) - a.radius;  // gap of the centre
  const double rise = side * a.half_length * a.axis.y();             // +axis end above centre
  int n = 0;
  if (height - rise < alert) {
    emit_wall(a.centre - a.half_length * a.axis, a.radius, w, height - rise, 1, out[n++]);
  }
  if (height + rise < alert) {
    emit_wall(a.centre + a.half_length * a.axis, a.radius, w, height + rise, 2, out[n++]);
  }
  return n;
}

}  // namespace granular
