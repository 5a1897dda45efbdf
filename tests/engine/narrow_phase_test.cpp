// Narrow phase against a brute-force geometric reference: the minimal core distance of each pair
// is found by sampling one core densely (exact distance from each sample to the other core) and
// refining around the best sample, which needs nothing from the closed forms under test.
#include "engine/narrow_phase.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <sstream>
#include <string>

#include "geometry/period.hpp"

namespace granular {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kMinRadius = 0.05;
constexpr double kSizeRatio = 19.0;
constexpr int kSamples = 2049;

using PairFn = int (*)(const Capsule&, const Capsule&, double, ContactPoint*);

// ---------------------------------------------------------------------------------------------
// Reference geometry

Vec2 core_point(const Capsule& c, double t) {
  return c.centre + t * c.axis;
}

double point_core_distance(const Vec2& p, const Capsule& c) {
  const double t = std::clamp((p - c.centre).dot(c.axis), -c.half_length, c.half_length);
  return (p - core_point(c, t)).norm();
}

// Minimum of a convex function on [lo, hi]: dense samples, then a ternary search over the two
// sample intervals around the best sample (convexity puts the minimum there).
template <class F>
double convex_min(F f, double lo, double hi) {
  if (hi <= lo) return f(lo);
  const double step = (hi - lo) / (kSamples - 1);
  double best_x = lo;
  double best = f(lo);
  for (int i = 1; i < kSamples; ++i) {
    const double x = i == kSamples - 1 ? hi : lo + i * step;
    const double v = f(x);
    if (v < best) best = v, best_x = x;
  }
  double l = std::max(lo, best_x - step);
  double r = std::min(hi, best_x + step);
  for (int it = 0; it < 100; ++it) {
    const double m1 = l + (r - l) / 3.0;
    const double m2 = r - (r - l) / 3.0;
    if (f(m1) < f(m2)) {
      r = m2;
    } else {
      l = m1;
    }
  }
  return std::min(best, f(0.5 * (l + r)));
}

double core_distance(const Capsule& a, const Capsule& b) {
  return convex_min([&](double s) { return point_core_distance(core_point(a, s), b); },
                    -a.half_length, a.half_length);
}

// Exact test for two non-parallel segments (the only use is with clearly non-parallel cores).
bool cores_intersect(const Capsule& a, const Capsule& b) {
  const Vec2 p1 = core_point(a, -a.half_length), p2 = core_point(a, a.half_length);
  const Vec2 q1 = core_point(b, -b.half_length), q2 = core_point(b, b.half_length);
  const double o1 = cross(p2 - p1, q1 - p1), o2 = cross(p2 - p1, q2 - p1);
  const double o3 = cross(q2 - q1, p1 - q1), o4 = cross(q2 - q1, p2 - q1);
  return o1 * o2 <= 0.0 && o3 * o4 <= 0.0;
}

double size_of(const Capsule& c) {
  return c.half_length + c.radius;
}

Capsule shifted(Capsule c, const Vec2& by) {
  c.centre += by;
  return c;
}

std::string describe(const Capsule& c) {
  std::ostringstream o;
  o.precision(17);
  o << "{centre (" << c.centre.x() << ", " << c.centre.y() << "), axis (" << c.axis.x() << ", "
    << c.axis.y() << "), h " << c.half_length << ", r " << c.radius << "}";
  return o.str();
}

std::string describe(const Capsule& a, const Capsule& b, double alert) {
  std::ostringstream o;
  o.precision(17);
  o << "A " << describe(a) << "\nB " << describe(b) << "\nalert " << alert;
  return o.str();
}

// ---------------------------------------------------------------------------------------------
// Random configurations

struct Gen {
  explicit Gen(std::uint64_t seed) : rng(seed) {}

  double uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  bool chance(double p) { return uniform(0.0, 1.0) < p; }

  double radius() { return kMinRadius * std::pow(kSizeRatio, uniform(0.0, 1.0)); }
  Vec2 position() { return Vec2(uniform(-50.0, 50.0), uniform(-50.0, 50.0)); }

  Capsule disk(const Vec2& centre) {
    return Capsule{centre, direction(uniform(0.0, 2.0 * kPi)), 0.0, radius()};
  }

  // Elongation lambda in (1, 5], so h = (lambda - 1) r up to 4r; one in ten nearly a disk.
  Capsule rcr(const Vec2& centre, double angle) {
    const double r = radius();
    const double lambda = chance(0.1) ? 1.0 + uniform(1e-4, 1e-2) : uniform(1.0, 5.0);
    return Capsule{centre, direction(angle), (lambda - 1.0) * r, r};
  }
  Capsule rcr(const Vec2& centre) { return rcr(centre, uniform(0.0, 2.0 * kPi)); }

  double alert(const Capsule& a, const Capsule& b) {
    return chance(0.05) ? 0.0 : uniform(0.0, 0.5) * std::min(a.radius, b.radius);
  }

  // B's centre at a random direction from A's, from coincident to beyond any contact.
  Vec2 around(const Capsule& a, double b_half_length, double b_radius, double alert) {
    const double reach = a.half_length + b_half_length + a.radius + b_radius + alert;
    return a.centre + uniform(0.0, 1.3) * reach * direction(uniform(0.0, 2.0 * kPi));
  }

  std::mt19937_64 rng;
};

// Builds B around A in place of gen.around, so the alert can depend on both radii.
template <class MakeB>
void random_pair(Gen& gen, const Capsule& a, MakeB make_b, Capsule& b, double& alert) {
  b = make_b(Vec2::Zero());
  alert = gen.alert(a, b);
  b.centre = gen.around(a, b.half_length, b.radius, alert);
}

// ---------------------------------------------------------------------------------------------
// Checks shared by the random tests

// Tolerance on lengths: 1e-9 of the pair's size, far above round-off at |x| ~ 50 and far below
// any geometric error.
double tolerance(const Capsule& a, const Capsule& b) {
  return 1e-9 * std::max(size_of(a), size_of(b));
}

// A point with normal n and gap g implies core points point - (g/2 + rA) n on A and
// point + (g/2 + rB) n on B, (g + rA + rB) apart along n: both must lie on their cores.
void expect_on_cores(const Capsule& a, const Capsule& b, const ContactPoint& p, double tol) {
  EXPECT_NEAR(p.normal.norm(), 1.0, 1e-12);
  const Vec2 ca = p.point - (0.5 * p.gap + a.radius) * p.normal;
  const Vec2 cb = p.point + (0.5 * p.gap + b.radius) * p.normal;
  EXPECT_NEAR(point_core_distance(ca, a), 0.0, tol) << "A's core point off A's core";
  EXPECT_NEAR(point_core_distance(cb, b), 0.0, tol) << "B's core point off B's core";
}

// A single point reported for cores that do not cross: the gap is the brute-force minimal gap,
// and the implied core points form a closest pair, so the normal runs from A to B.
void expect_single(const Capsule& a, const Capsule& b, const ContactPoint& p, double ref_gap,
                   double tol) {
  EXPECT_EQ(p.feature, 0);
  EXPECT_NEAR(p.gap, ref_gap, tol);
  expect_on_cores(a, b, p, tol);
}

// The expectation of the two-point rule, computed from the header's wording.
struct TwoPointCase {
  bool ambiguous = false;  // within round-off of one of the rule's thresholds
  bool two = false;
  double s[2] = {0.0, 0.0};    // ends of the overlap on A's core
  double gap[2] = {0.0, 0.0};  // brute-force gap at each end
};

TwoPointCase two_point_case(const Capsule& a, const Capsule& b, double alert, double tol) {
  TwoPointCase out;
  const double sin_angle = std::abs(cross(a.axis, b.axis));
  if (std::abs(sin_angle - kParallelSin) < 1e-12) out.ambiguous = true;
  if (sin_angle > kParallelSin) return out;
  const double t0 = (core_point(b, -b.half_length) - a.centre).dot(a.axis);
  const double t1 = (core_point(b, b.half_length) - a.centre).dot(a.axis);
  out.s[0] = std::max(-a.half_length, std::min(t0, t1));
  out.s[1] = std::min(a.half_length, std::max(t0, t1));
  const double min_overlap = kTwoPointMinOverlap * std::min(a.radius, b.radius);
  if (std::abs(out.s[1] - out.s[0] - min_overlap) < tol) out.ambiguous = true;
  if (out.s[1] - out.s[0] <= min_overlap) return out;
  for (int k = 0; k < 2; ++k) {
    out.gap[k] = point_core_distance(core_point(a, out.s[k]), b) - a.radius - b.radius;
    if (std::abs(out.gap[k] - alert) < 100.0 * tol) out.ambiguous = true;
  }
  out.two = out.gap[0] < alert && out.gap[1] < alert;
  return out;
}

struct RcrStats {
  int two = 0, single = 0, crossing = 0, none = 0;
};

// Checks one RCR-RCR configuration against the reference; returns false when it was skipped.
bool check_rcr_rcr(const Capsule& a, const Capsule& b, double alert, RcrStats& stats) {
  const double tol = tolerance(a, b);
  const double rsum = a.radius + b.radius;
  const TwoPointCase tp = two_point_case(a, b, alert, tol);
  const double ref_dist = core_distance(a, b);
  const double ref_gap = ref_dist - rsum;
  if (tp.ambiguous || std::abs(ref_gap - alert) < 100.0 * tol) return false;
  const bool crossing = ref_dist < tol;

  ContactPoint out[2];
  const int n = collide_rcr_rcr(a, b, alert, out);
  if (tp.two) {
    ++stats.two;
    EXPECT_EQ(n, 2);
    if (n != 2) return true;
    for (int k = 0; k < 2; ++k) {
      const ContactPoint& p = out[k];
      EXPECT_EQ(p.feature, k + 1);
      EXPECT_LT(p.gap, alert);
      EXPECT_NEAR(p.gap, tp.gap[k], tol);
      EXPECT_GE(p.gap, ref_gap - tol);
      expect_on_cores(a, b, p, tol);
      const Vec2 ca = p.point - (0.5 * p.gap + a.radius) * p.normal;
      EXPECT_NEAR((ca - core_point(a, tp.s[k])).norm(), 0.0, tol) << "not at the overlap end";
    }
    // Near-parallel cores that do not cross are closest at an end of their shared overlap.
    if (!crossing) {
      EXPECT_NEAR(std::min(out[0].gap, out[1].gap), ref_gap, tol);
    }
    return true;
  }

  if (ref_gap >= alert) {
    ++stats.none;
    EXPECT_EQ(n, 0);
    return true;
  }
  EXPECT_EQ(n, 1);
  if (n != 1) return true;
  if (crossing) {
    ++stats.crossing;
    EXPECT_EQ(out[0].feature, 0);
    EXPECT_LE(out[0].gap, -rsum + tol);
    expect_on_cores(a, b, out[0], tol);
    return true;
  }
  ++stats.single;
  expect_single(a, b, out[0], ref_gap, tol);

  // Swapping the pair mirrors a single closest-point contact, when the closest pair is unique.
  if (std::abs(cross(a.axis, b.axis)) > 0.05) {
    ContactPoint back[2];
    EXPECT_EQ(collide_rcr_rcr(b, a, alert, back), 1);
    EXPECT_NEAR(back[0].gap, out[0].gap, tol);
    EXPECT_NEAR((back[0].normal + out[0].normal).norm(), 0.0, 1e-9);
    EXPECT_NEAR((back[0].point - out[0].point).norm(), 0.0, tol);
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// Random tests, one per pair type

TEST(NarrowPhaseRandom, DiskDisk) {
  Gen gen(0x5eed0001);
  int reported = 0;
  for (int i = 0; i < 20000; ++i) {
    const Capsule a = gen.disk(gen.position());
    Capsule b;
    double alert;
    random_pair(
        gen, a, [&](const Vec2& c) { return gen.disk(c); }, b, alert);
    const double tol = tolerance(a, b);
    const double ref_dist = (b.centre - a.centre).norm();
    const double ref_gap = ref_dist - a.radius - b.radius;
    if (std::abs(ref_gap - alert) < 100.0 * tol || ref_dist < tol) continue;

    ContactPoint out[2];
    const int n = collide_disk_disk(a, b, alert, out);
    EXPECT_EQ(n, ref_gap < alert ? 1 : 0);
    if (n == 1) {
      ++reported;
      expect_single(a, b, out[0], ref_gap, tol);
    }
    if (HasFailure()) {
      ADD_FAILURE() << "configuration " << i << "\n" << describe(a, b, alert);
      return;
    }
  }
  EXPECT_GT(reported, 5000);
}

TEST(NarrowPhaseRandom, DiskRcr) {
  Gen gen(0x5eed0002);
  int reported = 0;
  for (int i = 0; i < 20000; ++i) {
    const Capsule b = gen.rcr(gen.position());
    Capsule a;
    double alert;
    // Here A is the disk: place it around the RCR.
    random_pair(
        gen, b, [&](const Vec2& c) { return gen.disk(c); }, a, alert);
    const double tol = tolerance(a, b);
    const double ref_dist =
        convex_min([&](double t) { return (core_point(b, t) - a.centre).norm(); }, -b.half_length,
                   b.half_length);
    const double ref_gap = ref_dist - a.radius - b.radius;
    if (std::abs(ref_gap - alert) < 100.0 * tol || ref_dist < tol) continue;

    ContactPoint out[2];
    const int n = collide_disk_rcr(a, b, alert, out);
    EXPECT_EQ(n, ref_gap < alert ? 1 : 0);
    if (n == 1) {
      ++reported;
      expect_single(a, b, out[0], ref_gap, tol);
    }
    if (HasFailure()) {
      ADD_FAILURE() << "configuration " << i << "\n" << describe(a, b, alert);
      return;
    }
  }
  EXPECT_GT(reported, 5000);
}

TEST(NarrowPhaseRandom, RcrRcr) {
  Gen gen(0x5eed0003);
  RcrStats stats;
  int checked = 0;
  for (int i = 0; i < 20000; ++i) {
    const Capsule a = gen.rcr(gen.position());
    Capsule b;
    double alert;
    random_pair(
        gen, a, [&](const Vec2& c) { return gen.rcr(c); }, b, alert);
    if (check_rcr_rcr(a, b, alert, stats)) ++checked;
    if (HasFailure()) {
      ADD_FAILURE() << "configuration " << i << "\n" << describe(a, b, alert);
      return;
    }
  }
  EXPECT_GT(checked, 19000);
  EXPECT_GT(stats.single, 3000);
  EXPECT_GT(stats.crossing, 1000);
  EXPECT_GT(stats.none, 3000);
}

// The caller sends an RCR A against a disk B to collide_rcr_rcr (h = 0 for B), so that path
// must give the closest-point contact too.
TEST(NarrowPhaseRandom, RcrDiskThroughRcrRcr) {
  Gen gen(0x5eed0009);
  RcrStats stats;
  for (int i = 0; i < 10000; ++i) {
    const Capsule a = gen.rcr(gen.position());
    Capsule b;
    double alert;
    random_pair(
        gen, a, [&](const Vec2& c) { return gen.disk(c); }, b, alert);
    check_rcr_rcr(a, b, alert, stats);
    if (HasFailure()) {
      ADD_FAILURE() << "configuration " << i << "\n" << describe(a, b, alert);
      return;
    }
  }
  EXPECT_EQ(stats.two, 0);
  EXPECT_GT(stats.single, 3000);
  EXPECT_GT(stats.none, 1000);
}

// Random orientations almost never fall within kParallelSin, so the two-point rule gets its own
// population: near-parallel or anti-parallel pairs (one in ten exactly so), side by side,
// staggered from full overlap to end to end, from crossing to beyond alert.
TEST(NarrowPhaseRandom, RcrRcrNearParallel) {
  Gen gen(0x5eed0004);
  RcrStats stats;
  int checked = 0;
  for (int i = 0; i < 20000; ++i) {
    const double angle = gen.uniform(0.0, 2.0 * kPi);
    const Capsule a = gen.rcr(gen.position(), angle);
    const bool flip = gen.chance(0.5);
    Capsule b = gen.rcr(Vec2::Zero(), angle + (flip ? kPi : 0.0) + gen.uniform(-0.015, 0.015));
    if (gen.chance(0.1)) b.axis = flip ? Vec2(-a.axis) : a.axis;
    const double alert = gen.alert(a, b);
    const double lateral = gen.uniform(-1.0, 1.0) * (a.radius + b.radius + 1.5 * alert);
    const double axial = gen.uniform(-1.0, 1.0) *
                         (a.half_length + b.half_length + 0.5 * std::min(a.radius, b.radius));
    b.centre = a.centre + axial * a.axis + lateral * perp(a.axis);
    if (check_rcr_rcr(a, b, alert, stats)) ++checked;
    if (HasFailure()) {
      ADD_FAILURE() << "configuration " << i << "\n" << describe(a, b, alert);
      return;
    }
  }
  EXPECT_GT(checked, 19000);
  EXPECT_GT(stats.two, 5000);
  EXPECT_GT(stats.single, 1000);
}

TEST(NarrowPhaseRandom, DiskWall) {
  Gen gen(0x5eed0005);
  int reported = 0;
  for (int i = 0; i < 20000; ++i) {
    const WallLine w{gen.uniform(-10.0, 10.0), gen.chance(0.5) ? 1 : -1};
    Capsule a = gen.disk(Vec2::Zero());
    const double alert = gen.alert(a, a);
    a.centre =
        Vec2(gen.uniform(-50.0, 50.0), w.level + w.side * gen.uniform(0.0, a.radius + 2.0 * alert));
    const double tol = 1e-9 * size_of(a);
    const double ref_gap = w.side * (a.centre.y() - w.level) - a.radius;
    if (std::abs(ref_gap - alert) < 100.0 * tol) continue;

    ContactPoint out[2];
    const int n = collide_disk_wall(a, w, alert, out);
    EXPECT_EQ(n, ref_gap < alert ? 1 : 0);
    if (n == 1) {
      ++reported;
      const ContactPoint& p = out[0];
      EXPECT_EQ(p.feature, 0);
      EXPECT_EQ(p.normal, Vec2(0.0, -w.side));
      EXPECT_NEAR(p.gap, ref_gap, tol);
      EXPECT_NEAR((p.point - (0.5 * p.gap + a.radius) * p.normal - a.centre).norm(), 0.0, tol);
      EXPECT_NEAR((p.point + 0.5 * p.gap * p.normal).y(), w.level, tol);
    }
    if (HasFailure()) {
      ADD_FAILURE() << "configuration " << i << " wall " << w.level << " side " << w.side << "\n"
                    << describe(a, a, alert);
      return;
    }
  }
  EXPECT_GT(reported, 5000);
}

TEST(NarrowPhaseRandom, RcrWall) {
  Gen gen(0x5eed0006);
  int one = 0, two = 0;
  for (int i = 0; i < 20000; ++i) {
    const WallLine w{gen.uniform(-10.0, 10.0), gen.chance(0.5) ? 1 : -1};
    // One in five lies flat, the way RCRs come to rest on a floor.
    Capsule a = gen.chance(0.2) ? gen.rcr(Vec2::Zero(), gen.chance(0.5) ? 0.0 : kPi)
                                : gen.rcr(Vec2::Zero());
    const double alert = gen.alert(a, a);
    a.centre = Vec2(gen.uniform(-50.0, 50.0),
                    w.level + w.side * gen.uniform(0.0, size_of(a) + 2.0 * alert));
    const double tol = 1e-9 * size_of(a);
    const double side = w.side;
    // Brute-force minimal gap over the core, and the header's per-end points.
    const double ref_gap =
        convex_min([&](double t) { return side * (core_point(a, t).y() - w.level); },
                   -a.half_length, a.half_length) -
        a.radius;
    const Vec2 ends[2] = {core_point(a, -a.half_length), core_point(a, a.half_length)};
    double end_gap[2];
    bool ambiguous = std::abs(ref_gap - alert) < 100.0 * tol;
    int expected = 0;
    for (int k = 0; k < 2; ++k) {
      end_gap[k] = side * (ends[k].y() - w.level) - a.radius;
      ambiguous = ambiguous || std::abs(end_gap[k] - alert) < 100.0 * tol;
      if (end_gap[k] < alert) ++expected;
    }
    if (ambiguous) continue;

    ContactPoint out[2];
    const int n = collide_rcr_wall(a, w, alert, out);
    EXPECT_EQ(n, expected);
    EXPECT_EQ(n > 0, ref_gap < alert);
    double min_gap = INFINITY;
    for (int j = 0; j < n; ++j) {
      const ContactPoint& p = out[j];
      const int k = p.feature - 1;
      ASSERT_TRUE(k == 0 || k == 1);
      if (j == 1) {
        EXPECT_EQ(k, 1) << "points must come in feature order";
      }
      EXPECT_LT(end_gap[k], alert);
      EXPECT_EQ(p.normal, Vec2(0.0, -side));
      EXPECT_NEAR(p.gap, end_gap[k], tol);
      EXPECT_NEAR((p.point - (0.5 * p.gap + a.radius) * p.normal - ends[k]).norm(), 0.0, tol);
      EXPECT_NEAR((p.point + 0.5 * p.gap * p.normal).y(), w.level, tol);
      min_gap = std::min(min_gap, p.gap);
    }
    if (n > 0) {
      EXPECT_NEAR(min_gap, ref_gap, tol);
    }
    if (n == 1) ++one;
    if (n == 2) ++two;
    if (HasFailure()) {
      ADD_FAILURE() << "configuration " << i << " wall " << w.level << " side " << w.side << "\n"
                    << describe(a, a, alert);
      return;
    }
  }
  EXPECT_GT(one, 3000);
  EXPECT_GT(two, 2000);
}

// The depth reported for crossing cores is documented as the shortest translation of B that
// separates the cores; compare it with a scan over directions of the exit distance of B.
TEST(NarrowPhaseRandom, CrossingCoresReportPenetrationDepth) {
  Gen gen(0x5eed0007);
  constexpr int kDirections = 720;
  for (int i = 0; i < 300; ++i) {
    const Capsule a = gen.rcr(gen.position());
    const double angle = std::atan2(a.axis.y(), a.axis.x()) + gen.uniform(0.1, kPi - 0.1);
    Capsule b = gen.rcr(Vec2::Zero(), angle);
    b.centre = core_point(a, gen.uniform(-0.99, 0.99) * a.half_length) -
               gen.uniform(-0.99, 0.99) * b.half_length * b.axis;
    ASSERT_TRUE(cores_intersect(a, b));
    const double tol = tolerance(a, b);

    ContactPoint out[2];
    ASSERT_EQ(collide_rcr_rcr(a, b, 0.0, out), 1);
    const double depth = -(out[0].gap + a.radius + b.radius);
    ASSERT_GE(depth, -tol);
    expect_on_cores(a, b, out[0], tol);

    const double far = size_of(a) + size_of(b);
    auto exit_distance = [&](const Vec2& dir) {
      double lo = 0.0, hi = far;
      for (int it = 0; it < 50; ++it) {
        const double mid = 0.5 * (lo + hi);
        (cores_intersect(a, shifted(b, mid * dir)) ? lo : hi) = mid;
      }
      return hi;
    };
    EXPECT_NEAR(exit_distance(out[0].normal), depth, tol) << "normal is not a way out";
    double best = far;
    for (int k = 0; k < kDirections; ++k) {
      best = std::min(best, exit_distance(direction(2.0 * kPi * k / kDirections)));
    }
    EXPECT_GE(best, depth - tol);
    EXPECT_LE(best, depth / std::cos(kPi / kDirections) + tol);
    if (HasFailure()) {
      ADD_FAILURE() << "configuration " << i << "\n" << describe(a, b, 0.0);
      return;
    }
  }
}

// The caller hands over B at its minimum image across the periodic boundary; the result must
// be the same pair's, translated, to round-off.
TEST(NarrowPhaseRandom, PeriodicImageMatchesTranslatedPair) {
  Gen gen(0x5eed0008);
  const Period period{-3.0, 37.0};
  struct Kind {
    PairFn fn;
    bool a_rcr, b_rcr;
  };
  const Kind kinds[] = {{collide_disk_disk, false, false},
                        {collide_disk_rcr, false, true},
                        {collide_rcr_rcr, true, true}};
  for (const Kind& kind : kinds) {
    int reported = 0;
    for (int i = 0; i < 3000; ++i) {
      const Vec2 near_origin(gen.uniform(-0.5, 0.5), gen.uniform(-5.0, 5.0));
      const Capsule a0 = kind.a_rcr ? gen.rcr(near_origin) : gen.disk(near_origin);
      Capsule b0;
      double alert;
      random_pair(
          gen, a0, [&](const Vec2& c) { return kind.b_rcr ? gen.rcr(c) : gen.disk(c); }, b0, alert);
      // The same pair with A just inside the right end of the box, so that B's stored
      // (wrapped) position is at the left end.
      const Vec2 shift(period.origin + period.length - 1.0, 0.0);
      const Capsule a = shifted(a0, shift);
      Capsule b = shifted(b0, shift);
      b.centre.x() = period.wrap(b.centre.x());
      b.centre.x() = a.centre.x() + period.min_image(b.centre.x() - a.centre.x());

      ContactPoint ref[2], out[2];
      const int n_ref = kind.fn(a0, b0, alert, ref);
      const int n = kind.fn(a, b, alert, out);
      EXPECT_EQ(n, n_ref);
      const double tol = 1e-12 * period.length;
      for (int k = 0; k < std::min(n, n_ref); ++k) {
        EXPECT_EQ(out[k].feature, ref[k].feature);
        EXPECT_NEAR(out[k].gap, ref[k].gap, tol);
        EXPECT_NEAR((out[k].normal - ref[k].normal).norm(), 0.0, 1e-10);
        EXPECT_NEAR((out[k].point - shift - ref[k].point).norm(), 0.0, tol);
      }
      reported += n > 0;
      if (HasFailure()) {
        ADD_FAILURE() << "configuration " << i << "\n" << describe(a0, b0, alert);
        return;
      }
    }
    EXPECT_GT(reported, 500);
  }
}

// ---------------------------------------------------------------------------------------------
// Hand-built cases

constexpr double kTight = 1e-12;

void expect_vec(const Vec2& got, const Vec2& want, double tol = kTight) {
  EXPECT_NEAR(got.x(), want.x(), tol);
  EXPECT_NEAR(got.y(), want.y(), tol);
}

// Two equal RCRs (r 0.5, h 1), B stacked on A with a gap of 0.02, offset by half its length.
TEST(NarrowPhaseCases, ParallelStackedGivesTwoEqualPoints) {
  const Capsule a{Vec2(0.0, 0.0), Vec2(1.0, 0.0), 1.0, 0.5};
  for (const Vec2& axis_b : {Vec2(1.0, 0.0), Vec2(-1.0, 0.0)}) {
    const Capsule b{Vec2(1.0, 1.02), axis_b, 1.0, 0.5};
    ContactPoint out[2];
    ASSERT_EQ(collide_rcr_rcr(a, b, 0.05, out), 2);
    // The overlap on A's core runs from s = 0 to s = 1.
    EXPECT_EQ(out[0].feature, 1);
    EXPECT_EQ(out[1].feature, 2);
    for (int k = 0; k < 2; ++k) {
      EXPECT_NEAR(out[k].gap, 0.02, kTight);
      expect_vec(out[k].normal, Vec2(0.0, 1.0));
      expect_vec(out[k].point, Vec2(static_cast<double>(k), 0.51));
    }
  }
}

// B's -axis end 1.02 above A's centre (gap 0.02) and B rising towards +x, so that the overlap
// on A's core is s in [0, 1] and the gap grows along it.
Capsule rising_over(double sin_tilt) {
  const Vec2 axis(std::sqrt(1.0 - sin_tilt * sin_tilt), sin_tilt);
  return Capsule{Vec2(0.0, 1.02) + 1.0 * axis, axis, 1.0, 0.5};
}

// Gap at s = 1 of rising_over: the distance of (1, 0) from B's core line, less the radii.
double rising_far_gap(double sin_tilt) {
  return 1.02 * std::sqrt(1.0 - sin_tilt * sin_tilt) + sin_tilt - 1.0;
}

TEST(NarrowPhaseCases, ParallelStackedTiltedBeyondLimitGivesOnePoint) {
  const Capsule a{Vec2(0.0, 0.0), Vec2(1.0, 0.0), 1.0, 0.5};
  ContactPoint out[2];
  ASSERT_EQ(collide_rcr_rcr(a, rising_over(2.0 * kParallelSin), 0.05, out), 1);
  EXPECT_EQ(out[0].feature, 0);
  EXPECT_NEAR(out[0].gap, 0.02, kTight);
  expect_vec(out[0].normal, Vec2(0.0, 1.0));
  expect_vec(out[0].point, Vec2(0.0, 0.51));

  // Tilted the same way within the limit: two points again, each with its own gap and normal.
  const double sin_tilt = 0.5 * kParallelSin;
  ASSERT_EQ(collide_rcr_rcr(a, rising_over(sin_tilt), 0.05, out), 2);
  EXPECT_NEAR(out[0].gap, 0.02, kTight);
  EXPECT_NEAR(out[1].gap, rising_far_gap(sin_tilt), kTight);
  expect_vec(out[0].normal, Vec2(0.0, 1.0));
  expect_vec(out[1].normal, Vec2(-sin_tilt, std::sqrt(1.0 - sin_tilt * sin_tilt)));
}

TEST(NarrowPhaseCases, NearParallelWithOneEndBeyondAlertFallsBackToOnePoint) {
  const Capsule a{Vec2(0.0, 0.0), Vec2(1.0, 0.0), 1.0, 0.5};
  const double sin_tilt = 0.5 * kParallelSin;
  // Gaps 0.02 and about 0.025 at the overlap ends: this alert keeps only the first.
  const double alert = 0.5 * (0.02 + rising_far_gap(sin_tilt));
  ContactPoint out[2];
  ASSERT_EQ(collide_rcr_rcr(a, rising_over(sin_tilt), alert, out), 1);
  EXPECT_EQ(out[0].feature, 0);
  EXPECT_NEAR(out[0].gap, 0.02, kTight);
  expect_vec(out[0].point, Vec2(0.0, 0.51));
}

TEST(NarrowPhaseCases, OverlapBelowMinimumGivesOnePoint) {
  const Capsule a{Vec2(0.0, 0.0), Vec2(1.0, 0.0), 1.0, 0.5};
  // B's -axis end sits above A's +axis end, offset back by half the minimum overlap.
  const double overlap = 0.5 * kTwoPointMinOverlap * 0.5;
  const Capsule b{Vec2(2.0 - overlap, 1.01), Vec2(1.0, 0.0), 1.0, 0.5};
  ContactPoint out[2];
  ASSERT_EQ(collide_rcr_rcr(a, b, 0.05, out), 1);
  EXPECT_EQ(out[0].feature, 0);
  EXPECT_NEAR(out[0].gap, 0.01, kTight);
  expect_vec(out[0].normal, Vec2(0.0, 1.0));
}

TEST(NarrowPhaseCases, ParallelEndToEndGivesOnePoint) {
  const Capsule a{Vec2(0.0, 0.0), Vec2(1.0, 0.0), 1.0, 0.5};
  for (const Vec2& axis_b : {Vec2(1.0, 0.0), Vec2(-1.0, 0.0)}) {
    const Capsule b{Vec2(3.01, 0.0), axis_b, 1.0, 0.5};
    ContactPoint out[2];
    ASSERT_EQ(collide_rcr_rcr(a, b, 0.05, out), 1);
    EXPECT_EQ(out[0].feature, 0);
    EXPECT_NEAR(out[0].gap, 0.01, kTight);
    expect_vec(out[0].normal, Vec2(1.0, 0.0));
    expect_vec(out[0].point, Vec2(1.505, 0.0));
    // Collinear and apart: not mistaken for crossing cores.
    EXPECT_EQ(collide_rcr_rcr(a, shifted(b, Vec2(1.0, 0.0)), 0.05, out), 0);
  }
}

TEST(NarrowPhaseCases, CollinearOverlappingCores) {
  const Capsule a{Vec2(0.0, 0.0), Vec2(1.0, 0.0), 1.0, 0.5};
  const Capsule b{Vec2(0.5, 0.0), Vec2(1.0, 0.0), 1.0, 0.5};
  ContactPoint out[2];
  ASSERT_EQ(collide_rcr_rcr(a, b, 0.0, out), 2);
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(out[k].gap, -1.0, kTight);
    EXPECT_NEAR(out[k].normal.norm(), 1.0, kTight);
    EXPECT_NEAR(out[k].normal.x(), 0.0, kTight);
  }
}

// Cores crossing at right angles at their centres: the documented depth is the shorter half
// core (the shortest way out), along the other core's perpendicular.
TEST(NarrowPhaseCases, CrossingCoresAtRightAngles) {
  const Capsule a{Vec2(0.0, 0.0), Vec2(1.0, 0.0), 2.0, 0.5};
  const Capsule b{Vec2(0.0, 0.0), Vec2(0.0, 1.0), 1.0, 0.25};
  ContactPoint out[2];
  ASSERT_EQ(collide_rcr_rcr(a, b, 0.0, out), 1);
  EXPECT_NEAR(out[0].gap, -0.75 - 1.0, kTight);
  EXPECT_NEAR(std::abs(out[0].normal.y()), 1.0, kTight);
}

TEST(NarrowPhaseCases, RcrFlatOnWallGivesTwoPoints) {
  const Capsule a{Vec2(2.0, 0.501), Vec2(1.0, 0.0), 1.0, 0.5};
  ContactPoint out[2];
  ASSERT_EQ(collide_rcr_wall(a, WallLine{0.0, 1}, 0.01, out), 2);
  EXPECT_EQ(out[0].feature, 1);
  EXPECT_EQ(out[1].feature, 2);
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(out[k].gap, 0.001, kTight);
    expect_vec(out[k].normal, Vec2(0.0, -1.0));
    expect_vec(out[k].point, Vec2(k == 0 ? 1.0 : 3.0, 0.0005));
  }
  // The same against a ceiling above it.
  ASSERT_EQ(collide_rcr_wall(a, WallLine{1.003, -1}, 0.01, out), 2);
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(out[k].gap, 0.002, kTight);
    expect_vec(out[k].normal, Vec2(0.0, 1.0));
    expect_vec(out[k].point, Vec2(k == 0 ? 1.0 : 3.0, 1.002));
  }
}

TEST(NarrowPhaseCases, RcrStandingOnWallGivesOnePoint) {
  ContactPoint out[2];
  const Capsule up{Vec2(0.0, 1.501), Vec2(0.0, 1.0), 1.0, 0.5};
  ASSERT_EQ(collide_rcr_wall(up, WallLine{0.0, 1}, 0.01, out), 1);
  EXPECT_EQ(out[0].feature, 1);
  EXPECT_NEAR(out[0].gap, 0.001, kTight);
  expect_vec(out[0].point, Vec2(0.0, 0.0005));

  const Capsule down{Vec2(0.0, 1.501), Vec2(0.0, -1.0), 1.0, 0.5};
  ASSERT_EQ(collide_rcr_wall(down, WallLine{0.0, 1}, 0.01, out), 1);
  EXPECT_EQ(out[0].feature, 2);
  EXPECT_NEAR(out[0].gap, 0.001, kTight);
}

TEST(NarrowPhaseCases, DiskOnWallsOfBothSides) {
  ContactPoint out[2];
  const Capsule disk{Vec2(4.0, 0.3), Vec2(1.0, 0.0), 0.0, 0.25};
  ASSERT_EQ(collide_disk_wall(disk, WallLine{0.0, 1}, 0.1, out), 1);
  EXPECT_EQ(out[0].feature, 0);
  EXPECT_NEAR(out[0].gap, 0.05, kTight);
  expect_vec(out[0].normal, Vec2(0.0, -1.0));
  expect_vec(out[0].point, Vec2(4.0, 0.025));
  EXPECT_EQ(collide_disk_wall(disk, WallLine{0.0, 1}, 0.04, out), 0);

  const Capsule high{Vec2(4.0, 0.7), Vec2(1.0, 0.0), 0.0, 0.25};
  ASSERT_EQ(collide_disk_wall(high, WallLine{1.0, -1}, 0.1, out), 1);
  EXPECT_NEAR(out[0].gap, 0.05, kTight);
  expect_vec(out[0].normal, Vec2(0.0, 1.0));
  expect_vec(out[0].point, Vec2(4.0, 0.975));

  // Overlapping a wall counts, with a negative gap.
  ASSERT_EQ(collide_disk_wall(high, WallLine{0.9, -1}, 0.0, out), 1);
  EXPECT_NEAR(out[0].gap, -0.05, kTight);
}

TEST(NarrowPhaseCases, DiskDiskDegenerateAndPlain) {
  ContactPoint out[2];
  const Capsule a{Vec2(1.0, 1.0), Vec2(1.0, 0.0), 0.0, 0.5};
  ASSERT_EQ(collide_disk_disk(a, Capsule{Vec2(1.0, 1.0), Vec2(0.0, 1.0), 0.0, 0.25}, 0.0, out), 1);
  EXPECT_NEAR(out[0].gap, -0.75, kTight);
  EXPECT_EQ(out[0].normal, Vec2(1.0, 0.0));

  ASSERT_EQ(collide_disk_disk(a, Capsule{Vec2(1.0, 2.0), Vec2(1.0, 0.0), 0.0, 0.25}, 0.5, out), 1);
  EXPECT_NEAR(out[0].gap, 0.25, kTight);
  expect_vec(out[0].normal, Vec2(0.0, 1.0));
  expect_vec(out[0].point, Vec2(1.0, 1.625));
  EXPECT_EQ(collide_disk_disk(a, Capsule{Vec2(1.0, 2.0), Vec2(1.0, 0.0), 0.0, 0.25}, 0.25, out), 0);
}

TEST(NarrowPhaseCases, DiskRcr) {
  ContactPoint out[2];
  const Capsule rcr{Vec2(0.0, 0.0), Vec2(0.0, 1.0), 1.0, 0.5};
  // Beside the core, and beyond its +axis end.
  ASSERT_EQ(collide_disk_rcr(Capsule{Vec2(-1.0, 0.5), Vec2(1.0, 0.0), 0.0, 0.25}, rcr, 0.5, out),
            1);
  EXPECT_NEAR(out[0].gap, 0.25, kTight);
  expect_vec(out[0].normal, Vec2(1.0, 0.0));
  expect_vec(out[0].point, Vec2(-0.625, 0.5));
  ASSERT_EQ(collide_disk_rcr(Capsule{Vec2(0.0, 2.0), Vec2(1.0, 0.0), 0.0, 0.25}, rcr, 0.5, out), 1);
  EXPECT_NEAR(out[0].gap, 0.25, kTight);
  expect_vec(out[0].normal, Vec2(0.0, -1.0));
  // Disk centre on the core: a unit normal across the core, full overlap.
  ASSERT_EQ(collide_disk_rcr(Capsule{Vec2(0.0, 0.3), Vec2(1.0, 0.0), 0.0, 0.25}, rcr, 0.0, out), 1);
  EXPECT_NEAR(out[0].gap, -0.75, kTight);
  EXPECT_NEAR(std::abs(out[0].normal.x()), 1.0, kTight);
}

}  // namespace
}  // namespace granular
