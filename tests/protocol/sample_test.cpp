#include "protocol/sample.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "geometry/shape.hpp"

namespace granular {
namespace {

RunParams params(ShapeCase c, double span, int n, std::uint64_t seed = 1) {
  RunParams p;
  p.shape_case = c;
  p.size_span = span;
  p.lambda_min = 1.0;
  p.lambda_max = 5.0;
  p.particles = n;
  p.seed = seed;
  return p;
}

const char* name(ShapeCase c) {
  return c == ShapeCase::A ? "A" : c == ShapeCase::B ? "B" : "Custom";
}

struct Classes {
  std::vector<double> share;     // fraction of the total area
  std::vector<double> max_area;  // largest grain of the class, as a fraction of the total
  std::vector<int> count;
};

// Ten (or `k`) equal-width classes of the normalised size u.
Classes classes_by_size(const std::vector<GrainDraw>& grains, double dmin, double dmax,
                        int k = 10) {
  Classes c{std::vector<double>(k, 0.0), std::vector<double>(k, 0.0), std::vector<int>(k, 0)};
  double total = 0.0;
  for (const GrainDraw& g : grains) {
    const double u = (g.d - dmin) / (dmax - dmin);
    const int i = std::clamp(static_cast<int>(u * k), 0, k - 1);
    const double a = rcr_area(g.d, g.lambda);
    c.share[i] += a;
    c.max_area[i] = std::max(c.max_area[i], a);
    c.count[i] += 1;
    total += a;
  }
  for (int i = 0; i < k; ++i) {
    c.share[i] /= total;
    c.max_area[i] /= total;
  }
  return c;
}

// Every class holds 1/k of the area within `rel` of that share plus the rounding of its grain
// count: one grain of the class (systematic sampling gets every count right to within one).
void expect_uniform(const Classes& c, double rel, const std::string& what) {
  const int k = static_cast<int>(c.share.size());
  const double target = 1.0 / k;
  double worst = 0.0;
  for (int i = 0; i < k; ++i) {
    EXPECT_LE(std::abs(c.share[i] - target), rel * target + c.max_area[i])
        << what << " class " << i << " share " << c.share[i] << " grains " << c.count[i];
    worst = std::max(worst, std::abs(c.share[i] - target) / target);
  }
  std::printf("%-34s worst class off by %5.2f %% (smallest class count %d)\n", what.c_str(),
              100.0 * worst, *std::min_element(c.count.begin(), c.count.end()));
}

TEST(Sample, VolumeUniformAcrossSizeClasses) {
  for (int n : {1000, 5000}) {
    for (double span : {0.3, 0.5, 0.9}) {
      for (ShapeCase c : {ShapeCase::A, ShapeCase::B}) {
        const RunParams p = params(c, span, n);
        const auto grains = draw_grains(p);
        ASSERT_EQ(grains.size(), static_cast<std::size_t>(n));
        const std::string what = "N=" + std::to_string(n) +
                                 " S=" + std::to_string(span).substr(0, 3) + " case " + name(c);
        const Classes k = classes_by_size(grains, 1.0 - span, 1.0 + span);
        expect_uniform(k, 0.03, what);
        // Where a class holds many grains, the rounding of one grain is small: 10 % relative is
        // then met outright.
        for (int i = 0; i < 10; ++i) {
          if (k.count[i] >= 20) {
            EXPECT_NEAR(k.share[i], 0.1, 0.01) << what << " class " << i;
          }
        }
      }
    }
  }
}

// With many grains even the largest class of the widest mix is uniform to 1 %: the draw follows
// the exact distribution, not just its coarse shares.
TEST(Sample, VolumeUniformForLargeSamplesAndFineClasses) {
  for (ShapeCase c : {ShapeCase::A, ShapeCase::B}) {
    RunParams p = params(c, 0.95, 100000, 7);
    p.lambda_max = 10.0;
    const auto grains = draw_grains(p);
    const Classes k10 = classes_by_size(grains, 0.05, 1.95);
    for (int i = 0; i < 10; ++i)
      EXPECT_NEAR(k10.share[i], 0.1, 0.001) << name(c) << " " << i;
    const Classes k50 = classes_by_size(grains, 0.05, 1.95, 50);
    expect_uniform(k50, 0.02, std::string("N=1e5 S=0.95 lmax=10 50 classes ") + name(c));
  }
}

TEST(Sample, SizesInRangeAndLambdaFollowsTheCase) {
  for (ShapeCase c : {ShapeCase::A, ShapeCase::B}) {
    for (double span : {0.1, 0.5, 0.9, 0.95}) {
      RunParams p = params(c, span, 3000, 3);
      p.lambda_min = 1.5;
      p.lambda_max = 4.0;
      const double dmin = 1.0 - span, dmax = 1.0 + span;
      double lo = 1e300, hi = 0.0;
      for (const GrainDraw& g : draw_grains(p)) {
        ASSERT_GE(g.d, dmin);
        ASSERT_LE(g.d, dmax);
        lo = std::min(lo, g.d);
        hi = std::max(hi, g.d);
        const double u = (g.d - dmin) / (dmax - dmin);
        const double expected = c == ShapeCase::A ? 1.5 + (g.d - dmin) / (dmax - dmin) * 2.5
                                                  : 1.5 + (dmax - g.d) / (dmax - dmin) * 2.5;
        ASSERT_NEAR(g.lambda, expected, 1e-12);
        ASSERT_NEAR(g.lambda, lambda_of_u(p, u), 1e-12);
      }
      // The stratified draw reaches both ends of the range.
      EXPECT_LT(lo, dmin + 0.01 * (dmax - dmin));
      EXPECT_GT(hi, dmax - 0.05 * (dmax - dmin));
    }
  }
}

TEST(Sample, MeanSizeScalesTheSizesOnly) {
  const RunParams p = params(ShapeCase::A, 0.5, 500);
  const auto one = draw_grains(p, 1.0);
  const auto two = draw_grains(p, 2.5);
  ASSERT_EQ(one.size(), two.size());
  for (std::size_t i = 0; i < one.size(); ++i) {
    EXPECT_NEAR(two[i].d, 2.5 * one[i].d, 1e-12);
    EXPECT_NEAR(two[i].lambda, one[i].lambda, 1e-12);
  }
}

TEST(Sample, AtZeroSpanCasesAAndBAreTheSameSample) {
  for (int n : {1, 7, 1000}) {
    const auto a = draw_grains(params(ShapeCase::A, 0.0, n, 11));
    const auto b = draw_grains(params(ShapeCase::B, 0.0, n, 11));
    ASSERT_EQ(a.size(), b.size());
    auto key = [](const GrainDraw& g) { return std::make_pair(g.d, g.lambda); };
    std::vector<std::pair<double, double>> ka, kb;
    for (const auto& g : a)
      ka.push_back(key(g));
    for (const auto& g : b)
      kb.push_back(key(g));
    std::sort(ka.begin(), ka.end());
    std::sort(kb.begin(), kb.end());
    EXPECT_EQ(ka, kb) << n;
    for (const auto& g : a)
      EXPECT_EQ(g.d, 1.0);
  }
  // The sample spans lambda_min..lambda_max, uniformly by area in lambda (the latent u).
  const auto a = draw_grains(params(ShapeCase::A, 0.0, 5000, 11));
  double lo = 1e300, hi = 0.0;
  for (const auto& g : a) {
    lo = std::min(lo, g.lambda);
    hi = std::max(hi, g.lambda);
  }
  EXPECT_LT(lo, 1.0 + 0.01 * 4.0);
  EXPECT_GT(hi, 5.0 - 0.01 * 4.0);
  // Area shares of ten classes of the latent u, recovered from lambda (d = 1 for all).
  double total = 0.0;
  std::vector<double> share(10, 0.0);
  for (const auto& g : a) {
    const int i = std::clamp(static_cast<int>((g.lambda - 1.0) / 4.0 * 10), 0, 9);
    share[i] += rcr_area(1.0, g.lambda);
    total += rcr_area(1.0, g.lambda);
  }
  for (int i = 0; i < 10; ++i)
    EXPECT_NEAR(share[i] / total, 0.1, 0.003) << i;
}

TEST(Sample, CustomTableInterpolatesAndClamps) {
  RunParams p = params(ShapeCase::Custom, 0.5, 2000);
  p.custom_lambda = {{0.2, 1.0}, {0.5, 4.0}, {0.8, 2.0}};
  EXPECT_DOUBLE_EQ(lambda_of_u(p, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(lambda_of_u(p, 0.2), 1.0);
  EXPECT_DOUBLE_EQ(lambda_of_u(p, 0.35), 2.5);
  EXPECT_DOUBLE_EQ(lambda_of_u(p, 0.5), 4.0);
  EXPECT_DOUBLE_EQ(lambda_of_u(p, 0.65), 3.0);
  EXPECT_DOUBLE_EQ(lambda_of_u(p, 0.8), 2.0);
  EXPECT_DOUBLE_EQ(lambda_of_u(p, 1.0), 2.0);
  EXPECT_DOUBLE_EQ(lambda_of_u(p, -3.0), 1.0);
  EXPECT_DOUBLE_EQ(lambda_of_u(p, 7.0), 2.0);
  const auto grains = draw_grains(p);
  for (const auto& g : grains) {
    const double u = (g.d - 0.5) / 1.0;
    const double expected = u <= 0.2   ? 1.0
                            : u <= 0.5 ? 1.0 + (u - 0.2) / 0.3 * 3.0
                            : u <= 0.8 ? 4.0 - (u - 0.5) / 0.3 * 2.0
                                       : 2.0;
    ASSERT_NEAR(g.lambda, expected, 1e-12) << u;
  }
  expect_uniform(classes_by_size(grains, 0.5, 1.5), 0.03, "custom table N=2000 S=0.5");
  // A single point: one shape for every size.
  p.custom_lambda = {{0.3, 2.0}};
  for (const auto& g : draw_grains(p))
    EXPECT_EQ(g.lambda, 2.0);
}

TEST(Sample, UniformShapeWhenLambdaMinEqualsMax) {
  for (double lambda : {1.0, 3.0}) {
    RunParams p = params(ShapeCase::B, 0.5, 1000);
    p.lambda_min = p.lambda_max = lambda;
    const auto grains = draw_grains(p);
    for (const auto& g : grains)
      EXPECT_EQ(g.lambda, lambda);
    expect_uniform(classes_by_size(grains, 0.5, 1.5), 0.03,
                   "uniform shape lambda=" + std::to_string(lambda).substr(0, 3));
  }
}

TEST(Sample, NumberMeanSize) {
  EXPECT_EQ(number_mean_size({}), 0.0);
  EXPECT_DOUBLE_EQ(number_mean_size({{1.0, 1.0}, {2.0, 3.0}}), 1.5);
  EXPECT_DOUBLE_EQ(number_mean_size(draw_grains(params(ShapeCase::A, 0.0, 100))), 1.0);
  // Disks uniform by area between 0.5 and 1.5: number density ~ 1/d^2, so
  // <d> = ln(3) / (1/0.5 - 1/1.5) = 0.824.
  RunParams p = params(ShapeCase::A, 0.5, 20000);
  p.lambda_max = 1.0;
  EXPECT_NEAR(number_mean_size(draw_grains(p)), std::log(3.0) / (2.0 - 1.0 / 1.5), 1e-4);
}

TEST(Sample, DeterministicPerSeed) {
  const auto a = draw_grains(params(ShapeCase::A, 0.9, 1000, 42));
  const auto b = draw_grains(params(ShapeCase::A, 0.9, 1000, 42));
  const auto c = draw_grains(params(ShapeCase::A, 0.9, 1000, 43));
  ASSERT_EQ(a.size(), b.size());
  std::size_t same = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].d, b[i].d);
    EXPECT_EQ(a[i].lambda, b[i].lambda);
    same += a[i].d == c[i].d ? 1 : 0;
  }
  EXPECT_LT(same, 10u);
  // The sizes themselves differ between seeds, not only their order.
  auto sorted = [](std::vector<GrainDraw> v) {
    std::vector<double> d;
    for (const auto& g : v)
      d.push_back(g.d);
    std::sort(d.begin(), d.end());
    return d;
  };
  EXPECT_NE(sorted(a), sorted(c));
}

// The draw uses no libm function and no implementation-defined distribution, so these values
// are the same on every platform that builds with -ffp-contract=off; a change here changes every
// study's samples.
TEST(Sample, ReproducibleValues) {
  const auto g = draw_grains(params(ShapeCase::A, 0.5, 1000, 1));
  std::printf("seed 1: d0 = %.17g lambda0 = %.17g d999 = %.17g\n", g[0].d, g[0].lambda, g[999].d);
  EXPECT_EQ(g[0].d, 0.52567825095810883);
  EXPECT_EQ(g[0].lambda, 1.1027130038324353);
  EXPECT_EQ(g[999].d, 0.61485141400226873);
}

template <typename Mutate>
void expect_invalid(Mutate mutate, const std::string& field) {
  RunParams p = params(ShapeCase::A, 0.5, 100);
  mutate(p);
  try {
    draw_grains(p);
    ADD_FAILURE() << "no exception for " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(Sample, InvalidInputsThrowNamingTheField) {
  const double nan = std::nan("");
  expect_invalid([](RunParams& p) { p.size_span = -0.1; }, "size_span");
  expect_invalid([](RunParams& p) { p.size_span = 0.96; }, "size_span");
  expect_invalid([&](RunParams& p) { p.size_span = nan; }, "size_span");
  expect_invalid([](RunParams& p) { p.lambda_min = 0.9; }, "lambda_min");
  expect_invalid([&](RunParams& p) { p.lambda_min = nan; }, "lambda_min");
  expect_invalid([](RunParams& p) { p.lambda_max = 0.99; }, "lambda_max");
  expect_invalid(
      [](RunParams& p) {
        p.lambda_min = 3.0;
        p.lambda_max = 2.0;
      },
      "lambda_max");
  expect_invalid([](RunParams& p) { p.lambda_max = 10.5; }, "lambda_max");
  expect_invalid([](RunParams& p) { p.particles = 0; }, "particles");
  expect_invalid([](RunParams& p) { p.particles = 200001; }, "particles");
  expect_invalid([](RunParams& p) { p.shape_case = ShapeCase::Custom; }, "custom_lambda");
  expect_invalid(
      [](RunParams& p) {
        p.shape_case = ShapeCase::Custom;
        p.custom_lambda = {{0.5, 2.0}, {0.4, 3.0}};
      },
      "custom_lambda[1].u");
  expect_invalid(
      [](RunParams& p) {
        p.shape_case = ShapeCase::Custom;
        p.custom_lambda = {{0.5, 2.0}, {0.5, 3.0}};
      },
      "custom_lambda[1].u");
  expect_invalid(
      [](RunParams& p) {
        p.shape_case = ShapeCase::Custom;
        p.custom_lambda = {{-0.1, 2.0}};
      },
      "custom_lambda[0].u");
  expect_invalid(
      [](RunParams& p) {
        p.shape_case = ShapeCase::Custom;
        p.custom_lambda = {{0.0, 2.0}, {1.1, 2.0}};
      },
      "custom_lambda[1].u");
  expect_invalid(
      [](RunParams& p) {
        p.shape_case = ShapeCase::Custom;
        p.custom_lambda = {{0.0, 2.0}, {1.0, 0.5}};
      },
      "custom_lambda[1].lambda");
  expect_invalid(
      [&](RunParams& p) {
        p.shape_case = ShapeCase::Custom;
        p.custom_lambda = {{0.0, nan}};
      },
      "custom_lambda[0].lambda");
  RunParams p = params(ShapeCase::A, 0.5, 100);
  EXPECT_THROW(draw_grains(p, 0.0), std::invalid_argument);
  EXPECT_THROW(draw_grains(p, -1.0), std::invalid_argument);
  // The bounds themselves are valid.
  p.size_span = 0.95;
  p.particles = 1;
  p.lambda_max = 10.0;
  EXPECT_NO_THROW(draw_grains(p));
  // A custom case ignores lambda_min and lambda_max (the proto sets them for A and B only).
  p.shape_case = ShapeCase::Custom;
  p.custom_lambda = {{0.0, 1.0}, {1.0, 10.0}};
  p.lambda_min = 0.0;
  EXPECT_NO_THROW(draw_grains(p));
}

TEST(Sample, RandomHelpers) {
  std::mt19937_64 rng(5);
  for (int i = 0; i < 1000; ++i) {
    const double u = uniform01(rng);
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    ASSERT_LT(uniform_below(rng, 7), 7u);
  }
  std::vector<int> v{0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
  shuffle_in_place(v, rng);
  std::vector<int> s = v;
  std::sort(s.begin(), s.end());
  EXPECT_EQ(s, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}));
}

}  // namespace
}  // namespace granular

namespace granular {
namespace {

// The scale computed from the distribution against samples actually drawn from it: the mean
// grain area of 20 000 grains (systematic sampling puts it within a grain's rounding of the
// expectation) and the longest drawn grain (never longer than the bound, and within 0.1 % of it,
// since the drawn quantiles reach u = 1 - 1/20 000).
TEST(Sample, ScaleMatchesTheGrainsDrawn) {
  RunParams custom = params(ShapeCase::Custom, 0.5, 20000);
  custom.custom_lambda = {{0.0, 1.0}, {0.4, 6.0}, {1.0, 2.0}};
  const RunParams cases[] = {
      params(ShapeCase::A, 0.6, 20000),   // longest at u = 1: 1.6 x 5
      params(ShapeCase::B, 0.9, 20000),   // longest inside: d grows while lambda falls
      params(ShapeCase::A, 0.0, 20000),   // equal sizes: the longest is lambda_max
      params(ShapeCase::B, 0.95, 20000),  // the widest range of sizes
      custom,                             // longest at the table's middle point: 0.9 x 6
  };
  for (const RunParams& p : cases) {
    const SampleScale scale = sample_scale(p);
    const std::vector<GrainDraw> grains = draw_grains(p);
    double area = 0.0, longest = 0.0;
    for (const GrainDraw& g : grains) {
      area += rcr_area(g.d, g.lambda);
      longest = std::max(longest, g.lambda * g.d);
    }
    const double mean_area = area / static_cast<double>(grains.size());
    const std::string what = std::string(name(p.shape_case)) + " S " + std::to_string(p.size_span);
    EXPECT_NEAR(mean_area, scale.mean_area, 1e-3 * scale.mean_area) << what;
    EXPECT_LE(longest, scale.longest * (1.0 + 1e-12)) << what;
    EXPECT_GE(longest, 0.999 * scale.longest) << what;
    // min_particles grains of that mean area, packed at 0.8, are a square 2.5 longest wide.
    const double side = std::sqrt(scale.min_particles * scale.mean_area / 0.8);
    EXPECT_GE(side, kMinCellInLongestGrains * scale.longest) << what;
    EXPECT_LT(std::sqrt((scale.min_particles - 1) * scale.mean_area / 0.8),
              kMinCellInLongestGrains * scale.longest)
        << what;
  }
  // Closed forms: case A at S = 0.6 has its longest grain 1.6 x 5 long; case B at S = 0.9
  // peaks where d (0.1 + 1.8 u) times lambda (5 - 4 u) does, at u = 8.6 / 14.4.
  EXPECT_NEAR(sample_scale(params(ShapeCase::A, 0.6, 100)).longest, 8.0, 1e-12);
  const double u = 8.6 / 14.4;
  EXPECT_NEAR(sample_scale(params(ShapeCase::B, 0.9, 100)).longest,
              (0.1 + 1.8 * u) * (5.0 - 4.0 * u), 1e-9);
  EXPECT_NEAR(sample_scale(custom).longest, 0.9 * 6.0, 1e-12);
}

// A custom grading: each piece of the table holds its rise of the area, and none where the
// table is flat.
TEST(Sample, CustomGradingHoldsTheTablesAreaShares) {
  for (const ShapeCase c : {ShapeCase::A, ShapeCase::B}) {
    RunParams p = params(c, 0.5, 20000);
    p.psd = {{0.0, 0.0}, {0.2, 0.5}, {0.6, 0.5}, {1.0, 1.0}};  // gap-graded: nothing in 0.2-0.6
    const std::vector<GrainDraw> grains = draw_grains(p);
    const double dmin = 0.5, dmax = 1.5;
    double total = 0.0, below = 0.0, gap = 0.0, above_08 = 0.0;
    for (const GrainDraw& g : grains) {
      const double u = (g.d - dmin) / (dmax - dmin);
      const double a = rcr_area(g.d, g.lambda);
      total += a;
      if (u < 0.2) below += a;
      if (u > 0.2 + 1e-6 && u < 0.6 - 1e-6) gap += a;
      if (u >= 0.8) above_08 += a;
      EXPECT_NEAR(g.lambda, lambda_of_u(p, u), 1e-9);
    }
    EXPECT_NEAR(below / total, 0.5, 0.005) << name(c);
    EXPECT_EQ(gap, 0.0) << name(c);
    EXPECT_NEAR(above_08 / total, 0.25, 0.005) << name(c);  // half of the last piece's 0.5
    // The scale follows the grading: the mean area of the grains drawn.
    EXPECT_NEAR(total / double(grains.size()), sample_scale(p).mean_area,
                1e-3 * sample_scale(p).mean_area)
        << name(c);
  }
  // The uniform table is the sample without one (to rounding); at S = 0 a table is not used.
  RunParams uniform = params(ShapeCase::A, 0.7, 500, 3), none = uniform;
  uniform.psd = {{0.0, 0.0}, {1.0, 1.0}};
  const auto a = draw_grains(uniform), b = draw_grains(none);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_NEAR(a[i].d, b[i].d, 1e-12);
    EXPECT_NEAR(a[i].lambda, b[i].lambda, 1e-11);
  }
  // A piece narrower than the table's grid step (2^-16) still holds its share: half the area
  // in a step 1e-7 wide at u = 0.3, the rest spread over [0.3, 1].
  RunParams step = params(ShapeCase::A, 0.5, 4000);
  step.psd = {{0.0, 0.0}, {0.3, 0.0}, {0.3000001, 0.5}, {1.0, 1.0}};
  const auto stepped = draw_grains(step);
  double total_area = 0.0, at_step = 0.0;
  for (const GrainDraw& g : stepped) {
    const double u = (g.d - 0.5) / 1.0;
    total_area += rcr_area(g.d, g.lambda);
    if (u >= 0.3 - 1e-9 && u <= 0.3000001 + 1e-9) at_step += rcr_area(g.d, g.lambda);
    EXPECT_GE(u, 0.3 - 1e-9);  // nothing below the step
  }
  EXPECT_NEAR(at_step / total_area, 0.5, 0.005);
  EXPECT_NEAR(total_area / double(stepped.size()), sample_scale(step).mean_area,
              2e-3 * sample_scale(step).mean_area);
  RunParams zero = params(ShapeCase::B, 0.0, 500, 3), plain = zero;
  zero.psd = {{0.0, 0.0}, {0.1, 0.9}, {1.0, 1.0}};
  const auto z = draw_grains(zero), w = draw_grains(plain);
  for (std::size_t i = 0; i < z.size(); ++i)
    EXPECT_EQ(z[i].lambda, w[i].lambda);
  // A table that is not a grading is refused, naming the point.
  const auto refused = [](std::vector<std::pair<double, double>> table, const std::string& field) {
    RunParams p = params(ShapeCase::A, 0.5, 100);
    p.psd = std::move(table);
    try {
      draw_grains(p);
      ADD_FAILURE() << field << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  refused({{0.0, 0.0}}, "psd");
  refused({{0.0, 0.1}, {1.0, 1.0}}, "psd[0].passing");
  refused({{0.0, 0.0}, {0.5, 0.6}, {0.5, 0.7}, {1.0, 1.0}}, "psd[2].u");
  refused({{0.0, 0.0}, {0.5, 0.6}, {0.7, 0.4}, {1.0, 1.0}}, "psd[2].passing");
  refused({{0.0, 0.0}, {0.5, 0.6}, {1.0, 0.9}}, "psd[2].passing");
}

TEST(Sample, ScaleIgnoresTheParticleCountAndValidatesTheRest) {
  RunParams p = params(ShapeCase::A, 0.6, 0);  // no grains asked for: the scale still exists
  EXPECT_EQ(sample_scale(p).min_particles, 334);
  p.lambda_max = 11.0;
  EXPECT_THROW(sample_scale(p), std::invalid_argument);
}

}  // namespace
}  // namespace granular
