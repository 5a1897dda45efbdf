#include "protocol/deposition.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <utility>
#include <vector>

#include "engine/aabb.hpp"
#include "engine/broad_phase.hpp"
#include "engine/narrow_phase.hpp"
#include "geometry/period.hpp"
#include "geometry/shape.hpp"
#include "protocol/sample.hpp"

namespace granular {
namespace {

// Far above any gap in a sample: every pair returns its point(s).
constexpr double kAlert = 1e300;

RunParams params(double span, double lambda_max, int n, std::uint64_t seed = 1) {
  RunParams p;
  p.shape_case = ShapeCase::A;
  p.size_span = span;
  p.lambda_min = 1.0;
  p.lambda_max = lambda_max;
  p.particles = n;
  p.seed = seed;
  return p;
}

Deposit make_deposit(const RunParams& p) {
  const auto grains = draw_grains(p);
  return deposit_grains(grains, suggested_period(grains), p.seed);
}

Capsule capsule(const PlacedGrain& g) {
  return {g.position, direction(g.angle), 0.5 * (g.lambda - 1.0) * g.d, 0.5 * g.d};
}

bool is_disk(const PlacedGrain& g) {
  return g.lambda == 1.0;
}

// Smallest gap between grains a and b, with b at its minimum image relative to a, by the
// engine's narrow phase (which wants the disk first in a mixed pair).
double pair_gap(const PlacedGrain& ga, const PlacedGrain& gb, const Period& period) {
  Capsule a = capsule(ga), b = capsule(gb);
  b.centre.x() = a.centre.x() + period.min_image(b.centre.x() - a.centre.x());
  ContactPoint pts[2];
  int n = 0;
  if (is_disk(ga) && is_disk(gb)) {
    n = collide_disk_disk(a, b, kAlert, pts);
  } else if (is_disk(ga)) {
    n = collide_disk_rcr(a, b, kAlert, pts);
  } else if (is_disk(gb)) {
    n = collide_disk_rcr(b, a, kAlert, pts);
  } else {
    n = collide_rcr_rcr(a, b, kAlert, pts);
  }
  double gap = 1e300;
  for (int k = 0; k < n; ++k)
    gap = std::min(gap, pts[k].gap);
  return gap;
}

double floor_gap(const PlacedGrain& g) {
  ContactPoint pts[2];
  const WallLine floor{0.0, +1};
  const int n = is_disk(g) ? collide_disk_wall(capsule(g), floor, kAlert, pts)
                           : collide_rcr_wall(capsule(g), floor, kAlert, pts);
  double gap = 1e300;
  for (int k = 0; k < n; ++k)
    gap = std::min(gap, pts[k].gap);
  return gap;
}

Aabb box(const PlacedGrain& g, double margin) {
  const Capsule c = capsule(g);
  const double ex = std::abs(c.axis.x()) * c.half_length + c.radius + margin;
  const double ey = std::abs(c.axis.y()) * c.half_length + c.radius + margin;
  return {c.centre.x() - ex, c.centre.y() - ey, c.centre.x() + ex, c.centre.y() + ey};
}

struct Check {
  double min_gap = 1e300;  // smallest gap of any pair (and the floor)
  double max_rest = 0.0;   // largest over grains of (smallest gap of the grain) / d
  double solid_fraction = 0.0;
};

// The basic properties of every deposit; the pairs come from the broad phase with boxes grown
// by `margin` (so that near-touching pairs are tested too).
Check check_deposit(const Deposit& dep, double margin) {
  const Period period{0.0, dep.period};
  const std::size_t n = dep.grains.size();
  std::vector<double> nearest(n, 1e300);
  Check c;
  double top = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const PlacedGrain& g = dep.grains[i];
    EXPECT_GE(g.position.x(), 0.0);
    EXPECT_LT(g.position.x(), dep.period);
    EXPECT_GE(g.angle, 0.0);
    EXPECT_LT(g.angle, std::numbers::pi);
    const double fg = floor_gap(g);
    EXPECT_GE(fg, 0.0) << "grain " << i << " below the floor";
    nearest[i] = fg;
    top = std::max(top, box(g, 0.0).hi_y);
  }
  EXPECT_DOUBLE_EQ(dep.height, top);
  std::vector<Aabb> boxes;
  for (const auto& g : dep.grains)
    boxes.push_back(box(g, margin));
  BroadPhase broad;
  broad.find_pairs(boxes, period);
  for (const BroadPair& p : broad.pairs()) {
    const double gap = pair_gap(dep.grains[p.i], dep.grains[p.j], period);
    c.min_gap = std::min(c.min_gap, gap);
    nearest[p.i] = std::min(nearest[p.i], gap);
    nearest[p.j] = std::min(nearest[p.j], gap);
  }
  for (std::size_t i = 0; i < n; ++i)
    c.max_rest = std::max(c.max_rest, nearest[i] / dep.grains[i].d);
  c.solid_fraction = solid_fraction(dep);
  return c;
}

TEST(Deposition, NoOverlapByBruteForce) {
  for (auto [span, lambda_max] : {std::pair{0.5, 1.0}, std::pair{0.5, 5.0}, std::pair{0.9, 5.0}}) {
    const Deposit dep = make_deposit(params(span, lambda_max, 1500, 3));
    const Period period{0.0, dep.period};
    double min_gap = 1e300;
    std::size_t touching = 0;
    for (std::size_t i = 0; i < dep.grains.size(); ++i) {
      for (std::size_t j = i + 1; j < dep.grains.size(); ++j) {
        const double gap = pair_gap(dep.grains[i], dep.grains[j], period);
        min_gap = std::min(min_gap, gap);
        touching += gap < 1e-6 ? 1 : 0;
        ASSERT_GE(gap, -1e-9) << i << " " << j;
      }
    }
    // Every grain rests on something: about one contact per grain (it stops at the first).
    EXPECT_GT(touching, dep.grains.size() / 2);
    std::printf("S %.1f lambda_max %.0f, 1500 grains: smallest gap %.3g, %zu touching pairs\n",
                span, lambda_max, min_gap, touching);
    // The broad-phase check finds the same smallest gap.
    EXPECT_EQ(check_deposit(dep, 1e-6).min_gap, min_gap);
  }
}

// Every grain above the floor, wrapped, not overlapping, and resting: dropped until contact, so
// its nearest neighbour (or the floor) is at the clearance (1e-9 of its size) and no further.
TEST(Deposition, NoOverlapAndSupportedForLargeWideMix) {
  const RunParams p = params(0.9, 5.0, 10000, 5);
  const auto grains = draw_grains(p);
  const double period = suggested_period(grains);
  const auto t0 = std::chrono::steady_clock::now();
  const Deposit dep = deposit_grains(grains, period, p.seed);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const Check c = check_deposit(dep, 1e-6);
  std::printf(
      "10000 grains S=0.9 lambda_max=5: deposited in %.3f s, period %.2f, height %.2f, "
      "solid fraction %.3f, smallest gap %.3g, largest rest gap %.3g d\n",
      seconds, dep.period, dep.height, c.solid_fraction, c.min_gap, c.max_rest);
  EXPECT_GE(c.min_gap, -1e-9);
  EXPECT_LT(c.max_rest, 1e-8);
  // The time is printed, not asserted: a loaded machine may take any time (docs/protocol.md
  // quotes the measured cost).
}

TEST(Deposition, SolidFractions) {
  std::printf("solid fraction of the deposit (2000 grains, case A, grain area / period height)\n");
  for (double lambda_max : {1.0, 5.0}) {
    for (double span : {0.0, 0.5, 0.9}) {
      const Deposit dep = make_deposit(params(span, lambda_max, 2000, 9));
      const Check c = check_deposit(dep, 1e-6);
      std::printf("  S = %.1f lambda_max = %.0f: %.3f\n", span, lambda_max, c.solid_fraction);
      EXPECT_GE(c.min_gap, -1e-9);
      EXPECT_LT(c.max_rest, 1e-8);
      EXPECT_GT(c.solid_fraction, lambda_max == 1.0 ? 0.65 : 0.55);
      EXPECT_LT(c.solid_fraction, 0.85);
    }
  }
}

// A single drop per grain (ballistic deposition) is far looser: why the default keeps the lowest
// of 32.
TEST(Deposition, SingleDropIsLoose) {
  const auto grains = draw_grains(params(0.5, 1.0, 2000, 9));
  const double period = suggested_period(grains);
  const Deposit one = deposit_grains(grains, period, 9, 1);
  const Deposit many = deposit_grains(grains, period, 9);
  const Check c = check_deposit(one, 1e-6);
  EXPECT_GE(c.min_gap, -1e-9);
  EXPECT_LT(c.max_rest, 1e-8);
  std::printf("disks S=0.5: solid fraction %.3f with 1 drop per grain, %.3f with %d\n",
              c.solid_fraction, solid_fraction(many), kDepositionTrials);
  EXPECT_LT(c.solid_fraction + 0.2, solid_fraction(many));
}

// Sizes stay mixed at every height (a largest-first order would put the large grains at the
// bottom): the area-weighted mean normalised size of each quarter of the height is near 0.5.
TEST(Deposition, NotSegregatedBySize) {
  for (double lambda_max : {1.0, 5.0}) {
    const double span = 0.5;
    const Deposit dep = make_deposit(params(span, lambda_max, 5000, 21));
    double a[4] = {0, 0, 0, 0}, au[4] = {0, 0, 0, 0};
    for (const auto& g : dep.grains) {
      const int b = std::clamp(static_cast<int>(g.position.y() / dep.height * 4), 0, 3);
      const double area = rcr_area(g.d, g.lambda);
      a[b] += area;
      au[b] += area * (g.d - (1.0 - span)) / (2.0 * span);
    }
    std::printf(
        "lambda_max %.0f: area-weighted mean u by quarter of the height: %.3f %.3f %.3f %.3f\n",
        lambda_max, au[0] / a[0], au[1] / a[1], au[2] / a[2], au[3] / a[3]);
    for (int b = 0; b < 4; ++b)
      EXPECT_NEAR(au[b] / a[b], 0.5, 0.08) << b;
  }
}

TEST(Deposition, DeterministicPerSeed) {
  const auto grains = draw_grains(params(0.5, 3.0, 800));
  const double period = suggested_period(grains);
  const Deposit a = deposit_grains(grains, period, 17);
  const Deposit b = deposit_grains(grains, period, 17);
  const Deposit c = deposit_grains(grains, period, 18);
  ASSERT_EQ(a.grains.size(), grains.size());
  EXPECT_EQ(a.height, b.height);
  std::size_t same = 0;
  for (std::size_t i = 0; i < a.grains.size(); ++i) {
    EXPECT_EQ(a.grains[i].position, b.grains[i].position);
    EXPECT_EQ(a.grains[i].angle, b.grains[i].angle);
    EXPECT_EQ(a.grains[i].d, grains[i].d);  // grains[i] is input grain i
    EXPECT_EQ(a.grains[i].lambda, grains[i].lambda);
    same += a.grains[i].position == c.grains[i].position ? 1 : 0;
  }
  EXPECT_EQ(same, 0u);
}

TEST(Deposition, SingleGrainsAndSmallPeriods) {
  // One disk lies on the floor.
  const Deposit one = deposit_grains({{1.0, 1.0}}, 3.0, 1);
  ASSERT_EQ(one.grains.size(), 1u);
  EXPECT_NEAR(one.grains[0].position.y(), 0.5, 1e-8);
  EXPECT_NEAR(one.height, 1.0, 1e-8);
  // Equal disks in a period of 2.2 sizes: at most two fit side by side, so a column builds up,
  // every grain meeting its neighbours across the boundary too.
  std::vector<GrainDraw> disks(50, {1.0, 1.0});
  const Deposit col = deposit_grains(disks, 2.2, 4);
  const Check c = check_deposit(col, 1e-6);
  EXPECT_GE(c.min_gap, -1e-9);
  EXPECT_LT(c.max_rest, 1e-8);
  // Not denser than the densest packing of disks.
  EXPECT_GT(col.height, 50.0 * std::numbers::pi / 4.0 / (2.2 * std::numbers::pi / std::sqrt(12.0)));
}

TEST(Deposition, SuggestedPeriod) {
  const auto grains = draw_grains(params(0.5, 5.0, 5000));
  const double area = total_area(grains);
  EXPECT_NEAR(suggested_period(grains), std::sqrt(area / 0.8), 1e-9);
  EXPECT_NEAR(suggested_period(grains, 4.0), 2.0 * std::sqrt(area / 0.8), 1e-9);
  // A few grains: the longest one sets the period.
  const std::vector<GrainDraw> few{{1.0, 5.0}, {0.5, 1.0}};
  EXPECT_DOUBLE_EQ(suggested_period(few), 15.0);  // 3 times the longest
  EXPECT_THROW(suggested_period({}), std::invalid_argument);
  EXPECT_THROW(suggested_period(few, 0.0), std::invalid_argument);
}

TEST(Deposition, InvalidInputsThrow) {
  const std::vector<GrainDraw> ok{{1.0, 2.0}};
  EXPECT_NO_THROW(deposit_grains(ok, 4.1, 1));
  EXPECT_THROW(deposit_grains(ok, 4.0, 1), std::invalid_argument);  // length 2 = period / 2
  EXPECT_THROW(deposit_grains(ok, 0.0, 1), std::invalid_argument);
  EXPECT_THROW(deposit_grains(ok, std::nan(""), 1), std::invalid_argument);
  EXPECT_THROW(deposit_grains({{0.0, 1.0}}, 10.0, 1), std::invalid_argument);
  EXPECT_THROW(deposit_grains({{1.0, 0.5}}, 10.0, 1), std::invalid_argument);
  EXPECT_THROW(deposit_grains(ok, 10.0, 1, 0), std::invalid_argument);
  EXPECT_TRUE(deposit_grains({}, 10.0, 1).grains.empty());
}

}  // namespace
}  // namespace granular
