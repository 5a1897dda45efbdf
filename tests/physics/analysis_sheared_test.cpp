// The analysis library on real sheared frames (120 grains, disks and RCRs, compressed then
// sheared a little, walls glued): the frame's stress is the engine's, the particle-based sum and
// the shape-class parts add up to it, connectivity() agrees with the analysis, and moving the
// sample across the periodic boundary changes nothing.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "analysis/frame_analysis.hpp"
#include "protocol/capture_frame.hpp"
#include "protocol/simple_shear.hpp"
#include "protocol/world_connectivity.hpp"
#include "protocol/world_stress.hpp"

namespace granular {
namespace {

RunParams params() {
  RunParams p;
  p.shape_case = ShapeCase::A;
  p.particles = 120;
  p.size_span = 0.5;
  p.lambda_min = 1.0;
  p.lambda_max = 4.0;
  p.inertial_number = 1e-2;  // ten times the study's, to keep the test short
  p.target_strain = 0.06;
  p.output_every_strain = 0.015;
  p.seed = 7;
  // A looser solver and a bounded compression keep the test short: the checks are identities
  // that hold on any frame with real contacts, not steady-state values.
  p.tolerance = 1e-3;
  return p;
}

constexpr std::int64_t kCompressSteps = 6000;

struct Sheared {
  std::vector<Frame> frames;                      // one per series row
  std::vector<StressState> engine_stress;         // contact_stress of the world at each
  std::vector<Connectivity> engine_connectivity;  // connectivity() of the world at each
};

// Prepared once per process (ctest runs each test in a process of its own: the checks on it are
// one test).
const Sheared& sheared() {
  static Sheared* s = [] {
    auto* out = new Sheared;
    SimpleShear run(params());
    std::vector<ContactRecord> records;
    ShearObserver obs;
    obs.on_row = [&](const SeriesRow& row) {
      run.world().contact_records(records);
      out->frames.push_back(capture_frame(run.world(), records, row.step, row.strain));
      out->engine_stress.push_back(
          contact_stress(run.world(), records, out->frames.back().volume()));
      out->engine_connectivity.push_back(connectivity(run.world(), records));
    };
    const auto t0 = std::chrono::steady_clock::now();
    const CompressionReport c = run.compress(kCompressSteps);
    const auto t1 = std::chrono::steady_clock::now();
    run.shear(obs);
    const auto t2 = std::chrono::steady_clock::now();
    std::printf("compression %lld steps (%s) %.1f s, shear %.1f s\n",
                static_cast<long long>(c.steps), c.reached ? "reached" : "budget",
                std::chrono::duration<double>(t1 - t0).count(),
                std::chrono::duration<double>(t2 - t1).count());
    return out;
  }();
  return *s;
}

double scale(const StressState& s) {
  return std::abs(s.xx) + std::abs(s.yy) + std::abs(s.xy) + std::abs(s.yx);
}

void stress_is_the_engines(const Frame& f, const StressState& e);

void stress_is_the_engines() {
  const Sheared& s = sheared();
  for (std::size_t k = 0; k < s.frames.size(); ++k) {
    SCOPED_TRACE(k);
    stress_is_the_engines(s.frames[k], s.engine_stress[k]);
  }
}

void stress_is_the_engines(const Frame& f, const StressState& e) {
  int glued = 0;
  for (std::int8_t g : f.glued)
    glued += g != 0;
  EXPECT_GT(glued, 0);  // the virtual contacts are exercised
  const StressState a = frame_stress(f);
  const double tol = 1e-13 * scale(e);
  EXPECT_NEAR(a.xx, e.xx, tol);
  EXPECT_NEAR(a.yy, e.yy, tol);
  EXPECT_NEAR(a.xy, e.xy, tol);
  EXPECT_NEAR(a.yx, e.yx, tol);
  EXPECT_NEAR(a.q_over_p(), e.q_over_p(), 1e-12);
  // The particle-based sum is the same stress (to round-off; the frame is not in exact
  // equilibrium, which this identity does not need).
  const StressState p = particle_stress(f);
  EXPECT_NEAR(p.xx, e.xx, tol);
  EXPECT_NEAR(p.yy, e.yy, tol);
  EXPECT_NEAR(p.xy, e.xy, tol);
  EXPECT_NEAR(p.yx, e.yx, tol);
  std::printf("q/p %.4f, p %.4f, sigma_yy %.4f, sigma_xy %.4f, sigma_yx %.4f\n", e.q_over_p(), e.p,
              e.yy, e.xy, e.yx);
}

void classes_add_up() {
  const Frame& f = sheared().frames.back();
  AnalysisOptions o;
  o.class_top = params().lambda_max;
  const FrameAnalysis a = analyze_frame(f, o);
  ASSERT_EQ(a.classes.size(), 3u);  // [1,2) [2,3) [3,4]
  double q = 0.0, p = 0.0, qp = 0.0;
  int grains = 0, carrying = 0;
  double z = 0.0;
  for (const ClassAnalysis& c : a.classes) {
    std::printf("class [%.0f,%.0f): %d grains, Z %.3f, c0 %.3f, q_i/p %.4f, p_i %.4f\n",
                c.lambda_low, c.lambda_high, c.grains, c.coordination, c.floating_fraction,
                c.q_over_p, c.p);
    q += c.q;
    p += c.p;
    qp += c.q_over_p;
    grains += c.grains;
    carrying += c.grains - c.floating;
    z += (c.grains - c.floating) * c.coordination;
  }
  const double tol = 1e-13 * scale(a.stress);
  EXPECT_NEAR(q, a.stress.q, tol);
  EXPECT_NEAR(p, a.stress.p, tol);
  EXPECT_NEAR(qp, a.stress.q_over_p(), 1e-12);
  EXPECT_EQ(grains, a.grains);
  EXPECT_EQ(carrying, a.grains - a.floating);
  EXPECT_NEAR(z / carrying, a.coordination, 1e-12);
  // A single class holds all: q_1 = q.
  AnalysisOptions one;
  one.class_width = 100.0;
  const FrameAnalysis b = analyze_frame(f, one);
  ASSERT_EQ(b.classes.size(), 1u);
  EXPECT_NEAR(b.classes[0].q, b.stress.q, tol);
  EXPECT_NEAR(b.classes[0].p, b.stress.p, tol);
}

void connectivity_agrees() {
  const Sheared& s = sheared();
  const FrameAnalysis a = analyze_frame(s.frames.back(), {});
  const Connectivity& e = s.engine_connectivity.back();
  EXPECT_EQ(e.grains, a.grains);
  EXPECT_EQ(e.floating, a.floating);
  EXPECT_EQ(e.active_pairs, a.carrying_pairs);
  EXPECT_DOUBLE_EQ(e.coordination, a.coordination);
  // A sheared frictional packing at I = 1e-2: Z near the isostatic 3, some floating grains but
  // not most.
  EXPECT_GT(a.coordination, 2.0);
  EXPECT_LT(a.coordination, 5.0);
  EXPECT_LT(a.floating_fraction, 0.5);
  std::printf("Z %.3f, c0 %.3f, branches %d, nu %.4f\n", a.coordination, a.floating_fraction,
              a.active_branches, a.solid_fraction);
  std::printf("moments:       a_B %.3f a_fn %.3f a_ft %.3f a_l %.3f -> q/p sum %.3f root %.3f\n",
              a.moments.branch.a, a.moments.radial_force.a, a.moments.orthoradial_force.a,
              a.moments.length.a, a.moments.q_over_p_sum(), a.moments.q_over_p_root());
  std::printf("least squares: a_B %.3f a_fn %.3f a_ft %.3f a_l %.3f -> q/p sum %.3f root %.3f\n",
              a.least_squares.branch.a, a.least_squares.radial_force.a,
              a.least_squares.orthoradial_force.a, a.least_squares.length.a,
              a.least_squares.q_over_p_sum(), a.least_squares.q_over_p_root());
}

void translation_changes_nothing() {
  const Frame& f = sheared().frames.back();
  const FrameAnalysis a = analyze_frame(f, {});
  std::vector<double> va;
  for_each_scalar(a, [&](const std::string&, double v, ScalarKind) { va.push_back(v); });
  for (double fraction : {0.37, 0.5, 0.93}) {
    SCOPED_TRACE(fraction);
    Frame g = f;
    const double shift = fraction * g.period_length;
    auto wrap = [&](double x) {
      double u = std::fmod(x + shift - g.period_origin, g.period_length);
      if (u < 0.0) u += g.period_length;
      return g.period_origin + u;
    };
    for (Vec2& x : g.position)
      x.x() = wrap(x.x());
    for (FrameContact& c : g.contacts)
      c.point.x() = wrap(c.point.x());
    const FrameAnalysis b = analyze_frame(g, {});
    std::size_t i = 0;
    for_each_scalar(b, [&](const std::string& name, double v, ScalarKind) {
      if (std::isnan(va[i]))
        EXPECT_TRUE(std::isnan(v)) << name;
      else
        EXPECT_NEAR(v, va[i], 1e-11 * (1.0 + std::abs(va[i]))) << name;
      ++i;
    });
  }
}

void window_over_the_rows() {
  const std::vector<Frame>& frames = sheared().frames;
  ASSERT_GE(frames.size(), 3u);
  const WindowAnalysis w = analyze_window(frames, {});
  EXPECT_EQ(w.frames, static_cast<int>(frames.size()));
  double mean = 0.0;
  for (const FrameAnalysis& a : w.per_frame)
    mean += a.stress.q_over_p();
  EXPECT_NEAR(w.scalar("q_over_p").mean, mean / double(frames.size()), 1e-14);
  EXPECT_GT(w.scalar("q_over_p").std, 0.0);  // a packing's q/p jumps from frame to frame
  double branches = 0.0, pooled = 0.0;
  for (const FrameAnalysis& a : w.per_frame)
    branches += a.active_branches;
  for (double c : w.distributions.count)
    pooled += c;
  EXPECT_EQ(pooled, branches);
}

TEST(AnalysisSheared, DescriptorsOfARealShearedFrame) {
  {
    SCOPED_TRACE("the frame's stress is the engine's");
    stress_is_the_engines();
  }
  {
    SCOPED_TRACE("shape classes add up to q and p");
    classes_add_up();
  }
  {
    SCOPED_TRACE("connectivity agrees");
    connectivity_agrees();
  }
  {
    SCOPED_TRACE("a translation across the period changes nothing");
    translation_changes_nothing();
  }
  {
    SCOPED_TRACE("a window over the rows");
    window_over_the_rows();
  }
}

}  // namespace
}  // namespace granular
