// The scaled samples of a prototype (protocol/scaled_samples.hpp), checked on the grains they
// draw, seen in the prototype's unit: every size below the cut, the removed area back in the
// band for replacement, each grain's own elongation kept or the prototype's distribution of
// elongation by area redrawn, the solid area held, bad prototypes refused by name.
#include "protocol/scaled_samples.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "geometry/shape.hpp"
#include "protocol/sample.hpp"

namespace granular {
namespace {

RunParams prototype(ShapeCase c, double span, int n) {
  RunParams p;
  p.shape_case = c;
  p.size_span = span;
  p.particles = n;
  p.seed = 5;
  return p;
}

// The grains of `s` in the prototype's unit.
std::vector<GrainDraw> in_prototype_unit(const ScaledSample& s) {
  std::vector<GrainDraw> g = draw_grains(s.params);
  for (GrainDraw& d : g)
    d.d *= s.size_factor;
  return g;
}

double area_of(const std::vector<GrainDraw>& grains) {
  double a = 0.0;
  for (const GrainDraw& g : grains)
    a += rcr_area(g.d, g.lambda);
  return a;
}

// The share of the area held by grains for which `pick` is true.
template <class Pick>
double share(const std::vector<GrainDraw>& grains, Pick pick) {
  double a = 0.0;
  for (const GrainDraw& g : grains)
    if (pick(g)) a += rcr_area(g.d, g.lambda);
  return a / area_of(grains);
}

TEST(ScaledSamples, EveryMethodKeepsToTheCutAndToTheSolidArea) {
  for (const ShapeCase c : {ShapeCase::A, ShapeCase::B}) {
    const RunParams proto = prototype(c, 0.6, 4000);
    const double cut = 0.7, dmin = 0.4, dmax = 1.6, dc = dmin + cut * (dmax - dmin);
    const std::vector<ScaledSample> scaled = scaled_samples(proto, cut);
    ASSERT_EQ(scaled.size(), 5u);
    const double proto_area = area_of(draw_grains(proto));
    for (const ScaledSample& s : scaled) {
      SCOPED_TRACE(std::string(to_string(c)) + ": " + s.label());
      const std::vector<GrainDraw> g = in_prototype_unit(s);
      double lo = 1e300, hi = 0.0;
      for (const GrainDraw& d : g) {
        lo = std::min(lo, d.d);
        hi = std::max(hi, d.d);
      }
      // Sizes within [dmin, d_c] (parallel: [dmin, dmax] / (dmax / d_c)).
      const double want_lo = s.method == ScalingMethod::Parallel ? dmin * dc / dmax : dmin;
      EXPECT_GE(lo, want_lo * (1.0 - 1e-9));
      EXPECT_LT(lo, want_lo * 1.02);
      EXPECT_LE(hi, dc * (1.0 + 1e-9));
      EXPECT_GT(hi, dc * 0.98);
      // The same solid area as the prototype, to about one grain.
      EXPECT_NEAR(area_of(g), proto_area, 0.002 * proto_area);
      EXPECT_EQ(s.params.seed, proto.seed);
      EXPECT_EQ(s.params.inertial_number, proto.inertial_number);
    }
    // Scalping and replacement keep the prototype's grading below the band; replacement puts
    // the removed area (1 - cut of it) into the band [u_b, cut], u_b = 2 cut - 1.
    const double db = dmin + (2.0 * cut - 1.0) * (dmax - dmin);
    const auto in_band = [&](const GrainDraw& d) { return d.d >= db; };
    const auto scalp = in_prototype_unit(scaled[0]);
    const auto replaced = in_prototype_unit(scaled[2]);
    EXPECT_NEAR(share(scalp, in_band), (cut - (2.0 * cut - 1.0)) / cut, 0.01);
    EXPECT_NEAR(share(replaced, in_band), 1.0 - (2.0 * cut - 1.0), 0.01);
    // Parallel gradation: the prototype's sample, N (d_max / d_c)^2 grains.
    EXPECT_EQ(scaled[4].params.size_span, proto.size_span);
    EXPECT_NEAR(scaled[4].params.particles, proto.particles * std::pow(dmax / dc, 2), 1.0);
  }
}

TEST(ScaledSamples, ShapesAreKeptOrRedrawnToThePrototypesDistribution) {
  const RunParams proto = prototype(ShapeCase::A, 0.6, 6000);
  const double cut = 0.75, dmin = 0.4, dmax = 1.6;
  const std::vector<ScaledSample> scaled = scaled_samples(proto, cut);
  const auto lambda_at = [&](double d) { return lambda_of_u(proto, (d - dmin) / (dmax - dmin)); };
  // Kept: every grain has the elongation its size had in the prototype.
  for (const int k : {0, 2})
    for (const GrainDraw& g : in_prototype_unit(scaled[std::size_t(k)]))
      ASSERT_NEAR(g.lambda, lambda_at(g.d), 1e-9) << scaled[std::size_t(k)].label();
  // Redrawn: the prototype's distribution of lambda by area (uniform from 1 to 5 in case A),
  // still growing with size; kept, the scaled samples lose the elongations above lambda(cut) = 4.
  const auto prototype_grains = draw_grains(proto);
  for (const double l : {2.0, 3.0, 4.0}) {
    const auto below = [l](const GrainDraw& g) { return g.lambda < l; };
    const double want = share(prototype_grains, below);
    EXPECT_NEAR(want, (l - 1.0) / 4.0, 0.01);
    EXPECT_NEAR(share(in_prototype_unit(scaled[1]), below), want, 0.01) << l;
    EXPECT_NEAR(share(in_prototype_unit(scaled[3]), below), want, 0.01) << l;
  }
  for (const GrainDraw& g : in_prototype_unit(scaled[0]))
    EXPECT_LE(g.lambda, 4.0 + 1e-9);
  double largest = 0.0, longest_at = 0.0;
  for (const GrainDraw& g : in_prototype_unit(scaled[3]))
    if (g.d > largest) {
      largest = g.d;
      longest_at = g.lambda;
    }
  EXPECT_GT(longest_at, 4.9);  // the largest grain is the most elongated, as in case A
}

TEST(ScaledSamples, BadPrototypesAreRefusedByName) {
  const auto refused = [](const RunParams& p, double cut, const std::string& name) {
    try {
      scaled_samples(p, cut);
      ADD_FAILURE() << name << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  };
  refused(prototype(ShapeCase::A, 0.5, 1000), 0.5, "cut");
  refused(prototype(ShapeCase::A, 0.5, 1000), 1.0, "cut");
  refused(prototype(ShapeCase::A, 0.0, 1000), 0.8, "size_span");
  RunParams custom = prototype(ShapeCase::Custom, 0.5, 1000);
  custom.custom_lambda = {{0.0, 1.0}, {1.0, 2.0}};
  refused(custom, 0.8, "CUSTOM");
  RunParams graded = prototype(ShapeCase::B, 0.5, 1000);
  graded.psd = {{0.0, 0.0}, {1.0, 1.0}};
  refused(graded, 0.8, "psd");
  refused(prototype(ShapeCase::A, 1.5, 1000), 0.8, "size_span");
}

}  // namespace
}  // namespace granular
