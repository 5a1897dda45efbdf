#include "engine/broad_phase.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <new>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

// Counts every allocation of this test program, to check that a warmed-up broad phase
// allocates nothing. Not inlined: GCC otherwise flags the malloc/free pairing inside
// std::vector (-Wmismatched-new-delete), although replacing both operators is legal.
namespace {
std::atomic<std::size_t> g_allocations{0};
}  // namespace

[[gnu::noinline]] void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void operator delete(void* p) noexcept {
  std::free(p);
}
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}

namespace granular {
namespace {

using PairList = std::vector<std::pair<std::uint32_t, std::uint32_t>>;

PairList as_list(const std::vector<BroadPair>& pairs) {
  PairList out;
  out.reserve(pairs.size());
  for (const BroadPair& p : pairs) {
    out.emplace_back(p.i, p.j);
  }
  return out;
}

// The definition of "overlap" the broad phase must reproduce bit for bit. Closed intervals
// are compared, so touching boxes overlap. With a period, of the two boxes the one with the
// smaller lo_x is moved up by the whole number of periods nearest to the lo_x difference (its
// minimum image relative to the other); with every box narrower than half a period no other
// image can overlap. Moving the lower box, rather than box j, keeps the rounding of the test
// independent of the order of the two boxes.
PairList brute_force(const std::vector<Aabb>& boxes, const Period& period) {
  PairList out;
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    for (std::size_t j = i + 1; j < boxes.size(); ++j) {
      const Aabb& a = boxes[i];
      const Aabb& b = boxes[j];
      if (a.lo_y > b.hi_y || b.lo_y > a.hi_y) continue;
      const Aabb& upper = a.lo_x >= b.lo_x ? a : b;
      const Aabb& lower = a.lo_x >= b.lo_x ? b : a;
      const double shift =
          period.active()
              ? period.length * std::nearbyint((upper.lo_x - lower.lo_x) / period.length)
              : 0.0;
      if (upper.lo_x > lower.hi_x + shift || lower.lo_x + shift > upper.hi_x) continue;
      out.emplace_back(static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j));
    }
  }
  return out;
}

// Sorted by (i, j), i < j, and therefore free of duplicates.
void expect_strictly_sorted(const PairList& pairs) {
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    ASSERT_LT(pairs[k].first, pairs[k].second) << "pair " << k;
    if (k > 0) {
      ASSERT_LT(pairs[k - 1], pairs[k]) << "pair " << k;
    }
  }
}

PairList run(BroadPhase& bp, const std::vector<Aabb>& boxes, const Period& period) {
  bp.find_pairs(boxes, period);
  return as_list(bp.pairs());
}

void expect_matches_brute_force(const std::vector<Aabb>& boxes, const Period& period) {
  BroadPhase bp;
  const PairList got = run(bp, boxes, period);
  expect_strictly_sorted(got);
  const PairList want = brute_force(boxes, period);
  ASSERT_EQ(got.size(), want.size());
  EXPECT_EQ(got, want);
}

struct SceneSpec {
  std::size_t n = 1000;
  double size_ratio = 1.0;      // largest over smallest grain size d
  double max_elongation = 1.0;  // capsule length over thickness, drawn uniformly in [1, max]
  double packing = 0.85;        // grain area over domain area
  bool periodic = false;
  double origin = 0.0;
  bool scatter_images = false;  // move some boxes by whole periods (lo_x far outside)
};

struct Scene {
  std::vector<Aabb> boxes;
  Period period;
};

// Bounding boxes of randomly placed, randomly oriented capsules (thickness d, core length
// (elongation - 1) d) whose sizes are uniform by area: the number density goes as 1/d^2, so
// every size class holds the same grain area, as in the engine's polydisperse samples.
Scene make_scene(const SceneSpec& spec, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  struct Grain {
    double d, elongation, angle;
  };
  std::vector<Grain> grains(spec.n);
  double area = 0.0;
  const double d_min = 1.0, d_max = spec.size_ratio;
  for (Grain& g : grains) {
    g.d = 1.0 / (1.0 / d_min - u01(rng) * (1.0 / d_min - 1.0 / d_max));
    g.elongation = 1.0 + (spec.max_elongation - 1.0) * u01(rng);
    g.angle = std::numbers::pi * u01(rng);
    area += std::numbers::pi * g.d * g.d / 4.0 + (g.elongation - 1.0) * g.d * g.d;
  }
  const double side = std::sqrt(area / spec.packing);

  Scene scene;
  if (spec.periodic) scene.period = Period{spec.origin, side};
  const double x0 = spec.periodic ? spec.origin : 0.0;
  for (Grain& g : grains) {
    double ex = 0.0, ey = 0.0;
    for (;;) {
      const double r = 0.5 * g.d, h = 0.5 * (g.elongation - 1.0) * g.d;
      ex = h * std::abs(std::cos(g.angle)) + r;
      ey = h * std::abs(std::sin(g.angle)) + r;
      // A small scene cannot hold the longest grains within half a period; make them rounder.
      if (!spec.periodic || 2.0 * ex < 0.45 * side) break;
      g.elongation = 1.0 + 0.5 * (g.elongation - 1.0);
      g.d *= 0.8;
    }
    double cx = x0 + side * u01(rng);
    const double cy = side * u01(rng);
    if (spec.scatter_images) {
      const int k = static_cast<int>(rng() % 5) - 2;
      cx += k * side;
    }
    scene.boxes.push_back({cx - ex, cy - ey, cx + ex, cy + ey});
  }
  return scene;
}

TEST(BroadPhase, EqualSizes) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    SceneSpec spec;
    spec.n = 1500;
    const Scene s = make_scene(spec, seed);
    expect_matches_brute_force(s.boxes, s.period);
  }
}

TEST(BroadPhase, PolydisperseElongated) {
  for (std::uint64_t seed : {11u, 12u, 13u}) {
    SceneSpec spec;
    spec.n = 2000;
    spec.size_ratio = 19.0;
    spec.max_elongation = 5.0;
    const Scene s = make_scene(spec, seed);
    expect_matches_brute_force(s.boxes, s.period);
  }
}

TEST(BroadPhase, PeriodicStraddlingAndOutside) {
  for (std::uint64_t seed : {21u, 22u, 23u}) {
    SceneSpec spec;
    spec.n = 2000;
    spec.size_ratio = 19.0;
    spec.max_elongation = 5.0;
    spec.periodic = true;
    spec.origin = -37.3;
    spec.scatter_images = seed != 21u;
    const Scene s = make_scene(spec, seed);
    // The scene must really exercise the seam: boxes across both ends and outside the period.
    const double lo = s.period.origin, hi = s.period.origin + s.period.length;
    const auto across = [&](double x) {
      return std::count_if(s.boxes.begin(), s.boxes.end(),
                           [&](const Aabb& b) { return b.lo_x < x && b.hi_x > x; });
    };
    if (!spec.scatter_images) {
      EXPECT_GT(across(lo), 5);
      EXPECT_GT(across(hi), 5);
    }
    EXPECT_TRUE(std::any_of(s.boxes.begin(), s.boxes.end(),
                            [&](const Aabb& b) { return b.lo_x < lo || b.lo_x >= hi; }));
    expect_matches_brute_force(s.boxes, s.period);

    // Moving boxes by whole periods must not change which pairs overlap. On a coarse dyadic
    // grid every coordinate and every shift is exact, so the geometry is exactly preserved.
    const auto coarse = [](double x) { return std::ldexp(std::round(std::ldexp(x, 20)), -20); };
    Scene dyadic = s;
    dyadic.period = Period{coarse(s.period.origin), coarse(s.period.length)};
    for (Aabb& b : dyadic.boxes) {
      b.lo_x = coarse(b.lo_x);
      b.hi_x = coarse(b.hi_x);
    }
    BroadPhase bp;
    const PairList base = run(bp, dyadic.boxes, dyadic.period);
    std::mt19937_64 rng(seed);
    for (Aabb& b : dyadic.boxes) {
      const double shift = dyadic.period.length * (static_cast<double>(rng() % 7) - 3.0);
      b.lo_x += shift;
      b.hi_x += shift;
    }
    EXPECT_EQ(run(bp, dyadic.boxes, dyadic.period), base);
    EXPECT_EQ(base, brute_force(dyadic.boxes, dyadic.period));
  }
}

TEST(BroadPhase, OneHugeBoxAmongSmallOnes) {
  for (const bool periodic : {false, true}) {
    SceneSpec spec;
    spec.n = 1500;
    spec.periodic = periodic;
    spec.origin = 5.0;
    Scene s = make_scene(spec, 31);
    const double side =
        periodic ? s.period.length
                 : std::sqrt(static_cast<double>(spec.n) * std::numbers::pi / 4.0 / 0.85);
    // Near half a period wide and straddling the seam when periodic; at a middle index so
    // it is neither the first nor the last of any pair.
    const double x = periodic ? spec.origin - 0.2 * side : 0.3 * side;
    s.boxes.insert(s.boxes.begin() + 700, Aabb{x, 0.1 * side, x + 0.49 * side, 0.9 * side});
    BroadPhase bp;
    const PairList got = run(bp, s.boxes, s.period);
    const auto with_huge = std::count_if(
        got.begin(), got.end(), [](const auto& p) { return p.first == 700 || p.second == 700; });
    EXPECT_GT(with_huge, 300);
    EXPECT_EQ(got, brute_force(s.boxes, s.period));
  }
}

// k_x by k_y unit squares on the integer lattice: every square touches its 8 neighbours, and
// their edges fall exactly on the grid's cell edges (cell size = box size = 1).
std::vector<Aabb> lattice(int kx, int ky, double x0) {
  std::vector<Aabb> boxes;
  for (int b = 0; b < ky; ++b) {
    for (int a = 0; a < kx; ++a) {
      boxes.push_back({x0 + a, 1.0 * b, x0 + (a + 1), b + 1.0});
    }
  }
  return boxes;
}

TEST(BroadPhase, TouchingBoxesOverlap) {
  {
    const std::vector<Aabb> boxes = lattice(7, 5, 0.0);
    BroadPhase bp;
    const PairList got = run(bp, boxes, Period{});
    EXPECT_EQ(bp.cell_size(), 1.0);
    EXPECT_EQ(got.size(), std::size_t{6 * 5 + 7 * 4 + 2 * 6 * 4});
    EXPECT_EQ(got, brute_force(boxes, Period{}));
  }
  // Periodic: the first and last columns also touch across the seam. Touching across the
  // seam is exact only where x + length is exact, hence the count only for dyadic origins.
  for (const double x0 : {0.0, 0.25, -2.0, 0.3}) {
    const std::vector<Aabb> boxes = lattice(7, 5, x0);
    const Period period{x0, 7.0};
    BroadPhase bp;
    const PairList got = run(bp, boxes, period);
    if (x0 != 0.3) {
      EXPECT_EQ(got.size(), std::size_t{7 * 5 + 7 * 4 + 2 * 7 * 4}) << "origin " << x0;
    }
    EXPECT_EQ(got, brute_force(boxes, period));
  }
  // Shared edges at arbitrary (non-representable-as-decimal) cut points: the shared value is
  // the same double in both boxes, so touching is exact.
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> step(0.05, 2.0);
  std::vector<double> xs{0.1}, ys{-0.7};
  for (int k = 0; k < 30; ++k) {
    xs.push_back(xs.back() + step(rng));
  }
  for (int k = 0; k < 20; ++k) {
    ys.push_back(ys.back() + step(rng));
  }
  std::vector<Aabb> boxes;
  for (std::size_t b = 0; b + 1 < ys.size(); ++b) {
    for (std::size_t a = 0; a + 1 < xs.size(); ++a) {
      boxes.push_back({xs[a], ys[b], xs[a + 1], ys[b + 1]});
    }
  }
  BroadPhase bp;
  const PairList got = run(bp, boxes, Period{});
  EXPECT_EQ(got.size(), std::size_t{29 * 20 + 30 * 19 + 2 * 29 * 19});
  EXPECT_EQ(got, brute_force(boxes, Period{}));
}

TEST(BroadPhase, TinyPeriodWithFewCells) {
  std::mt19937_64 rng(51);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  // With boxes about 1 tall the grid gets 1, 2, 3 ... columns; tall boxes keep the cell large.
  for (const double length : {0.6, 1.0, 1.5, 2.2, 3.1, 4.7}) {
    const Period period{-0.25, length};
    std::vector<Aabb> boxes;
    for (int k = 0; k < 400; ++k) {
      const double w = 0.49 * length * u01(rng);
      const double h = 0.2 + 1.6 * u01(rng);
      const double x = period.origin + (4.0 * u01(rng) - 1.5) * length;
      const double y = 60.0 * u01(rng);
      boxes.push_back({x, y, x + w, y + h});
    }
    expect_matches_brute_force(boxes, period);
  }
}

TEST(BroadPhase, NonPeriodicSparseAndDense) {
  for (const double packing : {0.1, 0.85, 3.0}) {
    SceneSpec spec;
    spec.n = 1200;
    spec.size_ratio = 5.0;
    spec.max_elongation = 3.0;
    spec.packing = packing;
    const Scene s = make_scene(spec, 61);
    expect_matches_brute_force(s.boxes, s.period);
  }
}

// Many small scenes whose coordinates sit on a coarse lattice (in units of the period when
// there is one), so that box edges often coincide with each other, with cell edges and with
// images across the seam: the cases where rounding could make the grid and the overlap test
// disagree.
TEST(BroadPhase, RandomCoincidentEdges) {
  std::mt19937_64 rng(81);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const auto pick = [&](int n) { return static_cast<int>(rng() % static_cast<unsigned>(n)); };
  for (int scene = 0; scene < 400; ++scene) {
    const bool periodic = scene % 3 != 0;
    const double length = std::vector<double>{0.7, 1.0, 3.0, 10.0, 0.1 * 37, 12.9}[pick(6)];
    const double origin = std::vector<double>{0.0, -1.0, 0.3, -length / 3.0, 1e3}[pick(5)];
    const Period period = periodic ? Period{origin, length} : Period{};
    const int steps = 1 + pick(24);  // lattice steps per period
    const double unit = length / steps;
    std::vector<Aabb> boxes;
    const int n = 1 + pick(150);
    for (int k = 0; k < n; ++k) {
      const int w = pick(std::max(1, (steps - 1) / 2));  // < half a period
      const int h = pick(6);
      const int x = pick(5 * steps) - 2 * steps, y = pick(30);
      boxes.push_back({origin + x * unit, y * unit, origin + (x + w) * unit, (y + h) * unit});
    }
    BroadPhase bp;
    const PairList got = run(bp, boxes, period);
    ASSERT_EQ(got, brute_force(boxes, period))
        << "scene " << scene << " length " << length << " origin " << origin << " steps " << steps;
  }
}

TEST(BroadPhase, DegenerateInputs) {
  BroadPhase bp;
  EXPECT_TRUE(run(bp, {}, Period{}).empty());
  EXPECT_TRUE(run(bp, {}, Period{0.0, 1.0}).empty());
  EXPECT_TRUE(run(bp, {{0, 0, 1, 1}}, Period{}).empty());
  EXPECT_TRUE(run(bp, {{0, 0, 1, 1}}, Period{0.0, 3.0}).empty());
  // Points, all in one place: every pair touches.
  const std::vector<Aabb> points(50, Aabb{2.5, -1.0, 2.5, -1.0});
  EXPECT_EQ(run(bp, points, Period{}).size(), std::size_t{50 * 49 / 2});
  EXPECT_EQ(run(bp, points, Period{0.0, 1.0}).size(), std::size_t{50 * 49 / 2});
  // Boxes on one horizontal line (zero height extent) and on one vertical line.
  std::vector<Aabb> row, column;
  for (int k = 0; k < 300; ++k) {
    row.push_back({0.5 * k, 1.0, 0.5 * k + 0.6, 1.0});
    column.push_back({1.0, 0.5 * k, 1.0, 0.5 * k + 0.6});
  }
  EXPECT_EQ(run(bp, row, Period{}), brute_force(row, Period{}));
  EXPECT_EQ(run(bp, column, Period{}), brute_force(column, Period{}));
  EXPECT_EQ(run(bp, row, Period{0.0, 150.0}), brute_force(row, Period{0.0, 150.0}));
}

TEST(BroadPhase, StateIsReusedCleanly) {
  SceneSpec a_spec;
  a_spec.n = 1500;
  a_spec.size_ratio = 19.0;
  a_spec.max_elongation = 5.0;
  a_spec.periodic = true;
  a_spec.origin = 3.0;
  const Scene a = make_scene(a_spec, 71);
  SceneSpec b_spec;
  b_spec.n = 400;
  const Scene b = make_scene(b_spec, 72);
  SceneSpec c_spec = a_spec;
  c_spec.n = 3000;
  c_spec.periodic = false;
  const Scene c = make_scene(c_spec, 73);

  BroadPhase bp;
  const PairList first = run(bp, a.boxes, a.period);
  EXPECT_EQ(run(bp, b.boxes, b.period), brute_force(b.boxes, b.period));
  EXPECT_EQ(run(bp, a.boxes, a.period), first);
  EXPECT_EQ(run(bp, c.boxes, c.period), brute_force(c.boxes, c.period));
  EXPECT_EQ(run(bp, a.boxes, a.period), first);
  EXPECT_TRUE(run(bp, {}, Period{}).empty());
  EXPECT_EQ(run(bp, a.boxes, a.period), first);
  EXPECT_EQ(first, brute_force(a.boxes, a.period));
}

TEST(BroadPhase, SteadyStateDoesNotAllocate) {
  SceneSpec spec;
  spec.n = 3000;
  spec.size_ratio = 19.0;
  spec.max_elongation = 5.0;
  spec.periodic = true;
  const Scene a = make_scene(spec, 91);
  spec.n = 1000;
  spec.periodic = false;
  const Scene b = make_scene(spec, 92);

  BroadPhase bp;
  bp.find_pairs(a.boxes, a.period);
  bp.find_pairs(b.boxes, b.period);
  const std::size_t before = g_allocations.load();
  bp.find_pairs(a.boxes, a.period);
  bp.find_pairs(a.boxes, a.period);
  EXPECT_EQ(g_allocations.load(), before);
  EXPECT_FALSE(bp.pairs().empty());
}

TEST(BroadPhase, RejectsBoxTooWideForThePeriod) {
  std::vector<Aabb> boxes = lattice(10, 2, 0.0);
  const Period period{0.0, 10.0};
  boxes[7].hi_x = boxes[7].lo_x + 5.0;  // exactly half the period: the image is ambiguous

  BroadPhase bp;
  const std::vector<Aabb> fine = lattice(10, 2, 0.0);
  const PairList before = run(bp, fine, period);
  try {
    bp.find_pairs(boxes, period);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("box 7"), std::string::npos) << what;
    EXPECT_NE(what.find("width 5"), std::string::npos) << what;
    EXPECT_NE(what.find("length 10"), std::string::npos) << what;
  }
  EXPECT_EQ(as_list(bp.pairs()), before);  // a refused call changes nothing

  boxes[7].hi_x = boxes[7].lo_x + 4.999;
  EXPECT_NO_THROW(bp.find_pairs(boxes, period));
  EXPECT_NO_THROW(bp.find_pairs(boxes, Period{}));  // no limit without a period
}

TEST(BroadPhase, BoxesManyPeriodsAwayStillPair) {
  // Far images of a pair that touches across the seam, and a box too far to index.
  std::vector<Aabb> boxes{{9.0 + 3000.0, 0, 10.0 + 3000.0, 1}, {-5000.0, 0.5, -4999.0, 2}};
  const Period period{0.0, 10.0};
  BroadPhase bp;
  EXPECT_EQ(run(bp, boxes, period), (PairList{{0, 1}}));
  boxes.push_back({1e15, 0, 1e15 + 1, 1});
  EXPECT_THROW(bp.find_pairs(boxes, period), std::invalid_argument);
}

TEST(BroadPhase, RejectsInvalidBoxes) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (const Aabb bad : {Aabb{nan, 0, 1, 1}, Aabb{0, 0, 1, inf}, Aabb{1, 0, 0, 1}}) {
    std::vector<Aabb> boxes = lattice(4, 4, 0.0);
    boxes[3] = bad;
    BroadPhase bp;
    try {
      bp.find_pairs(boxes, Period{});
      FAIL() << "expected std::invalid_argument";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("box 3"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace granular
