// Stress, solid fraction, shape classes, orientation, windows and the JSON form on hand-built
// frames with answers worked out by hand (analysis/frame_analysis.hpp, analysis/analysis_json.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "analysis/analysis_json.hpp"
#include "analysis/frame_analysis.hpp"
#include "tests/support/refusal.hpp"

namespace granular {
namespace {

constexpr double kPi = std::numbers::pi;

Frame empty_box(double length, double height) {
  Frame f;
  f.period_length = length;
  f.bottom_level = 0.0;
  f.top_level = height;
  return f;
}

void add_grain(Frame& f, Vec2 x, double d, double lambda = 1.0, double angle = 0.0) {
  f.position.push_back(x);
  f.angle.push_back(angle);
  f.diameter.push_back(d);
  f.lambda.push_back(lambda);
  f.velocity.emplace_back(0.0, 0.0);
  f.angular_velocity.push_back(0.0);
  f.glued.push_back(0);
}

// A point contact from a to b (b a grain, or a wall code) at `point` with normal n (a to b)
// and forces fn, ft on b; the branch by the Frame's rules, minimum image across the period.
void contact(Frame& f, int a, int b, Vec2 point, Vec2 n, double fn, double ft = 0.0) {
  FrameContact c;
  c.a = a;
  c.b = b;
  c.point = point;
  c.normal = n.normalized();
  c.fn = fn;
  c.ft = ft;
  if (b >= 0) {
    Vec2 l = f.position[b] - f.position[a];
    l.x() -= f.period_length * std::nearbyint(l.x() / f.period_length);
    c.branch = l;
  } else {
    c.branch = point - f.position[a];
  }
  f.contacts.push_back(c);
}

// Two unit disks stacked between walls 2 apart in a period of 1, each contact carrying P L = 1:
// sigma_yy = (0.5 + 1 + 0.5) / (1 x 2) = 1 = P, all else 0.
Frame column() {
  Frame f = empty_box(1.0, 2.0);
  add_grain(f, Vec2(0.5, 0.5), 1.0);
  add_grain(f, Vec2(0.5, 1.5), 1.0);
  contact(f, 0, kBottomWall, Vec2(0.5, 0.0), Vec2(0, -1), 1.0);
  contact(f, 0, 1, Vec2(0.5, 1.0), Vec2(0, 1), 1.0);
  contact(f, 1, kTopWall, Vec2(0.5, 2.0), Vec2(0, 1), 1.0);
  return f;
}

TEST(AnalysisFrame, StressOfAColumnByHand) {
  const Frame f = column();
  const StressState s = frame_stress(f);
  EXPECT_DOUBLE_EQ(s.yy, 1.0);
  EXPECT_DOUBLE_EQ(s.xx, 0.0);
  EXPECT_DOUBLE_EQ(s.xy, 0.0);
  EXPECT_DOUBLE_EQ(s.p, 0.5);
  EXPECT_DOUBLE_EQ(s.q, 0.5);
  EXPECT_DOUBLE_EQ(s.major_angle, kPi / 2);
  EXPECT_DOUBLE_EQ(solid_fraction(f), 2.0 * (kPi / 4.0) / 2.0);
  // The particles are in equilibrium (each gets +1 and -1 along y): the particle-based sum is
  // the contact sum.
  const StressState p = particle_stress(f);
  EXPECT_DOUBLE_EQ(p.yy, 1.0);
  EXPECT_DOUBLE_EQ(p.xx, 0.0);
}

TEST(AnalysisFrame, AGluedGrainPassesItsLoadThroughAVirtualContact) {
  // Glue the bottom disk to the bottom wall: its wall contact disappears (one rigid body), the
  // virtual contact from its centre to the wall line carries what it takes from grain 1.
  Frame f = column();
  f.contacts.erase(f.contacts.begin());
  f.glued[0] = -1;
  const StressState s = frame_stress(f);
  EXPECT_DOUBLE_EQ(s.yy, 1.0);
  EXPECT_DOUBLE_EQ(particle_stress(f).yy, 1.0);
  const FrameAnalysis a = analyze_frame(f, {});
  EXPECT_EQ(a.floating, 0);  // the glue bond is grain 0's second contact
  EXPECT_EQ(a.active_wall_contacts, 2);
}

TEST(AnalysisFrame, SolidFractionOfRoundedCapRectangles) {
  Frame f = empty_box(10.0, 4.0);
  add_grain(f, Vec2(2, 2), 1.0);
  add_grain(f, Vec2(5, 2), 0.5, 3.0, 0.3);
  // pi d^2/4 + (lambda - 1) d^2.
  EXPECT_DOUBLE_EQ(solid_fraction(f), (kPi / 4 + kPi * 0.25 / 4 + 2.0 * 0.25) / 40.0);
}

// A frame with forces in every direction, not in equilibrium, across the periodic seam, with
// RCRs of three classes and a glued grain.
Frame mixed_frame() {
  Frame f = empty_box(6.0, 5.0);
  add_grain(f, Vec2(0.4, 1.0), 1.0, 1.0);       // 0 near the left edge
  add_grain(f, Vec2(5.5, 1.3), 1.0, 2.5, 0.4);  // 1 near the right edge: touches 0 across
  add_grain(f, Vec2(1.2, 2.2), 0.8, 3.5, 2.0);  // 2
  add_grain(f, Vec2(4.5, 2.6), 1.2, 1.5, 1.0);  // 3
  add_grain(f, Vec2(2.8, 0.5), 1.0, 4.9, 0.0);  // 4 glued to the bottom
  f.glued[4] = -1;
  contact(f, 0, 1, Vec2(-0.1, 1.1), Vec2(-1, 0.3), 0.8, 0.2);  // point left of the origin
  contact(f, 0, 2, Vec2(0.8, 1.6), Vec2(1, 1.5), 1.1, -0.3);
  contact(f, 1, 3, Vec2(5.0, 2.0), Vec2(-1, 1.3), 0.6, 0.1);
  contact(f, 2, 4, Vec2(2.0, 1.4), Vec2(1, -1), 0.9, 0.05);
  contact(f, 4, 3, Vec2(3.6, 1.5), Vec2(1, 1.1), 0.7, -0.2);
  contact(f, 0, kBottomWall, Vec2(0.4, 0.0), Vec2(0, -1), 0.5, 0.1);
  contact(f, 3, kTopWall, Vec2(4.5, 5.0), Vec2(0, 1), 0.4, 0.0);
  return f;
}

TEST(AnalysisFrame, ParticleSumEqualsContactSumAndClassesAddUp) {
  const Frame f = mixed_frame();
  f.validate();
  const StressState s = frame_stress(f);
  const StressState p = particle_stress(f);
  EXPECT_NEAR(p.xx, s.xx, 1e-14);
  EXPECT_NEAR(p.xy, s.xy, 1e-14);
  EXPECT_NEAR(p.yx, s.yx, 1e-14);
  EXPECT_NEAR(p.yy, s.yy, 1e-14);
  AnalysisOptions o;
  o.class_top = 5.0;
  const FrameAnalysis a = analyze_frame(f, o);
  ASSERT_EQ(a.classes.size(), 4u);  // [1,2) [2,3) [3,4) [4,5]
  EXPECT_EQ(a.classes[0].grains, 2);
  EXPECT_EQ(a.classes[1].grains, 1);
  EXPECT_EQ(a.classes[2].grains, 1);
  EXPECT_EQ(a.classes[3].grains, 1);
  double q = 0.0, pp = 0.0, area = 0.0, qp = 0.0;
  for (const ClassAnalysis& c : a.classes) {
    q += c.q;
    pp += c.p;
    area += c.area_fraction;
    qp += c.q_over_p;
  }
  EXPECT_NEAR(q, a.stress.q, 1e-14);
  EXPECT_NEAR(pp, a.stress.p, 1e-14);
  EXPECT_NEAR(area, 1.0, 1e-14);
  EXPECT_NEAR(qp, a.stress.q_over_p(), 1e-13);
  // One class holding everything: q_1 = q.
  AnalysisOptions one;
  one.class_width = 10.0;
  const FrameAnalysis b = analyze_frame(f, one);
  ASSERT_EQ(b.classes.size(), 1u);
  EXPECT_NEAR(b.classes[0].q, b.stress.q, 1e-14);
  EXPECT_NEAR(b.classes[0].q_own, b.stress.q, 1e-14);
  EXPECT_NEAR(b.classes[0].p, b.stress.p, 1e-14);
}

// The same sample moved by a distance in x, positions and points wrapped into the period:
// every descriptor is the same.
TEST(AnalysisFrame, TranslationAcrossThePeriodicBoundaryChangesNothing) {
  const Frame f = mixed_frame();
  for (double shift : {0.7, 3.1, -2.45, 6.0 * 7 + 0.2}) {
    SCOPED_TRACE(shift);
    Frame g = f;
    auto wrap = [&](double x) {
      double u = std::fmod(x, g.period_length);
      return u < 0 ? u + g.period_length : u;
    };
    for (Vec2& x : g.position)
      x.x() = wrap(x.x() + shift);
    for (FrameContact& c : g.contacts)
      c.point.x() = wrap(c.point.x() + shift);
    const FrameAnalysis a = analyze_frame(f, {}), b = analyze_frame(g, {});
    std::vector<double> va, vb;
    for_each_scalar(a, [&](const std::string&, double v, ScalarKind) { va.push_back(v); });
    for_each_scalar(b, [&](const std::string&, double v, ScalarKind) { vb.push_back(v); });
    ASSERT_EQ(va.size(), vb.size());
    for (std::size_t i = 0; i < va.size(); ++i) {
      if (std::isnan(va[i])) {
        EXPECT_TRUE(std::isnan(vb[i])) << i;
        continue;
      }
      EXPECT_NEAR(va[i], vb[i], 1e-12 * (1.0 + std::abs(va[i]))) << i;
    }
  }
}

TEST(AnalysisFrame, ShapeClassEdges) {
  const ShapeClassBins b = shape_class_bins(1.0, 5.0, 1.0);
  EXPECT_EQ(b.count, 4);
  EXPECT_EQ(b.of(1.0), 0);
  EXPECT_EQ(b.of(1.999), 0);
  EXPECT_EQ(b.of(2.0), 1);
  EXPECT_EQ(b.of(4.0), 3);
  EXPECT_EQ(b.of(5.0), 3);                              // the last class is closed: [4, 5]
  EXPECT_EQ(shape_class_bins(1.0, 0.0, 4.5).count, 4);  // up to the largest lambda
  EXPECT_EQ(shape_class_bins(1.0, 0.0, 1.0).count, 1);  // disks only
  EXPECT_EQ(shape_class_bins(0.5, 3.0, 1.0).count, 4);
  EXPECT_NE(testing::refusal([] { shape_class_bins(0.0, 5.0, 1.0); }).find("width 0"),
            std::string::npos);
  EXPECT_NE(testing::refusal([] { shape_class_bins(1.0, 0.5, 1.0); }).find("0.5"),
            std::string::npos);
}

TEST(AnalysisFrame, OrientationOfElongatedGrains) {
  Frame f = empty_box(10.0, 10.0);
  // Axes at 20 and 40 degrees (one given as 220 degrees: an axis has no head) and a disk at an
  // angle that must not count.
  const double d20 = 20.0 * kPi / 180.0, d40 = 40.0 * kPi / 180.0;
  add_grain(f, Vec2(1, 1), 1.0, 3.0, d20);
  add_grain(f, Vec2(3, 1), 1.0, 2.0, d40 + kPi);
  add_grain(f, Vec2(5, 1), 1.0, 1.0, 1.3);
  const FrameAnalysis a = analyze_frame(f, {});
  EXPECT_EQ(a.orientation.grains, 2);
  EXPECT_NEAR(a.orientation.mean_angle, 30.0 * kPi / 180.0, 1e-12);
  EXPECT_NEAR(a.orientation.order, std::cos(d20), 1e-12);  // |<e^{2i phi}>| = cos(2 x 10 deg)
  EXPECT_NEAR(a.orientation.mean_inclination, 30.0 * kPi / 180.0, 1e-12);
  // 2 T_1 - 1 is the same number.
  const double t1 = 0.5 * (a.orientation.txx + a.orientation.tyy) +
                    std::hypot(0.5 * (a.orientation.txx - a.orientation.tyy), a.orientation.txy);
  EXPECT_NEAR(2.0 * t1 - 1.0, a.orientation.order, 1e-12);
  // An axis at 170 degrees is inclined 10 degrees to the horizontal.
  Frame g = empty_box(10.0, 10.0);
  add_grain(g, Vec2(1, 1), 1.0, 3.0, 170.0 * kPi / 180.0);
  EXPECT_NEAR(analyze_frame(g, {}).orientation.mean_inclination, 10.0 * kPi / 180.0, 1e-12);
}

TEST(AnalysisFrame, WindowMeansAndSpreads) {
  // Two frames of one sample whose stress differs: the window's mean and population std.
  Frame f1 = column(), f2 = column();
  for (FrameContact& c : f2.contacts)
    c.fn = 3.0;
  f1.strain = 1.0;
  f2.strain = 1.1;
  f2.step = 10;
  const Frame frames[2] = {f1, f2};
  const WindowAnalysis w = analyze_window(frames, {});
  EXPECT_EQ(w.frames, 2);
  EXPECT_EQ(w.last_step, 10);
  EXPECT_DOUBLE_EQ(w.strain_to, 1.1);
  EXPECT_DOUBLE_EQ(w.scalar("stress.yy").mean, 2.0);
  EXPECT_DOUBLE_EQ(w.scalar("stress.yy").std, 1.0);
  EXPECT_DOUBLE_EQ(w.scalar("q_over_p").mean, 1.0);
  EXPECT_DOUBLE_EQ(w.scalar("q_over_p").std, 0.0);
  EXPECT_EQ(w.per_frame.size(), 2u);
  EXPECT_NE(testing::refusal([&] { (void)w.scalar("no_such"); }).find("no_such"),
            std::string::npos);
  // The pooled fabric: the single vertical branch of each frame, forces 1 and 3.
  double branches = 0.0;
  for (int k = 0; k < w.distributions.bins; ++k) {
    branches += w.distributions.count[k];
    if (w.distributions.count[k] > 0.0) {
      EXPECT_DOUBLE_EQ(w.distributions.count[k], 2.0);
      EXPECT_DOUBLE_EQ(w.distributions.radial_force[k], 2.0);
      EXPECT_NEAR(w.distributions.centre(k), kPi / 2, w.distributions.bin_width());
    }
  }
  EXPECT_EQ(branches, 2.0);
  // Directions wobbling about 0 = pi average to 0, not to pi/2.
  Frame r1 = empty_box(10.0, 10.0), r2 = empty_box(10.0, 10.0);
  add_grain(r1, Vec2(1, 1), 1.0, 3.0, 0.05);
  add_grain(r2, Vec2(1, 1), 1.0, 3.0, kPi - 0.05);
  const Frame rods[2] = {r1, r2};
  const WindowAnalysis wr = analyze_window(rods, {});
  const ScalarStat& o = wr.scalar("orientation.mean_angle");
  EXPECT_EQ(o.kind, ScalarKind::Axial);
  EXPECT_NEAR(std::min(o.mean, kPi - o.mean), 0.0, 1e-12);
  EXPECT_NEAR(o.std, 0.05, 1e-12);
  // Refusals: an empty window, and frames of different samples.
  EXPECT_NE(testing::refusal([] { analyze_window({}, {}); }).find("0 frames"), std::string::npos);
  const Frame mixed[2] = {f1, r1};
  EXPECT_NE(testing::refusal([&] { analyze_window(mixed, {}); }).find("grains"), std::string::npos);
}

TEST(AnalysisFrame, OptionsAreValidated) {
  AnalysisOptions o;
  o.bins = 0;
  EXPECT_NE(testing::refusal([&] { analyze_frame(column(), o); }).find("bin count 0"),
            std::string::npos);
  o = {};
  o.class_width = -1.0;
  EXPECT_NE(testing::refusal([&] { analyze_frame(column(), o); }).find("-1"), std::string::npos);
  o = {};
  o.force_threshold = std::nan("");
  EXPECT_NE(testing::refusal([&] { analyze_frame(column(), o); }).find("threshold"),
            std::string::npos);
  // A frame that fails validation is refused before any analysis.
  Frame bad = column();
  bad.contacts[1].b = 7;
  EXPECT_NE(testing::refusal([&] { analyze_frame(bad, {}); }).find("b = 7"), std::string::npos);
}

TEST(AnalysisFrame, JsonForm) {
  const FrameAnalysis a = analyze_frame(mixed_frame(), {});
  const nlohmann::json j = to_json(a);
  EXPECT_DOUBLE_EQ(j["stress"]["q_over_p"].get<double>(), a.stress.q_over_p());
  EXPECT_EQ(j["connectivity"]["active_branches"].get<int>(), a.active_branches);
  EXPECT_EQ(j["fabric"]["fit"], "moments");
  EXPECT_DOUBLE_EQ(j["fabric"]["moments"]["branch"]["a"].get<double>(), a.moments.branch.a);
  EXPECT_EQ(j["distributions"]["probability"].size(), 36u);
  EXPECT_EQ(j["classes"].size(), a.classes.size());
  // Undetermined values are null: the column's single vertical branch leaves bin 0 empty and
  // too few filled bins for a least-squares fit.
  const nlohmann::json c = to_json(analyze_frame(column(), {}));
  EXPECT_TRUE(c["distributions"]["radial_force"][0].is_null());
  EXPECT_TRUE(c["fabric"]["least_squares"]["radial_force"]["a"].is_null());
  EXPECT_FALSE(c["fabric"]["moments"]["radial_force"]["a"].is_null());
  // Sections.
  const nlohmann::json s = to_json(a, AnalysisSection::Stress);
  EXPECT_TRUE(s.contains("stress"));
  EXPECT_FALSE(s.contains("fabric"));
  EXPECT_FALSE(s.contains("classes"));
  EXPECT_EQ(analysis_section_from_string("classes"), AnalysisSection::Classes);
  EXPECT_NE(testing::refusal([] { analysis_section_from_string("forces"); }).find("forces"),
            std::string::npos);
  // Every scalar once, by name.
  std::size_t n = 0;
  for_each_scalar(a, [&](const std::string&, double, ScalarKind) { ++n; });
  EXPECT_EQ(scalars_json(a).size(), n);
  const Frame frames[2] = {mixed_frame(), mixed_frame()};
  const nlohmann::json w = to_json(analyze_window(frames, {}), AnalysisSection::All, true);
  EXPECT_EQ(w["scalars"].size(), n);
  EXPECT_DOUBLE_EQ(w["scalars"]["q"]["std"].get<double>(), 0.0);
  EXPECT_EQ(w["per_frame"].size(), 2u);
}

}  // namespace
}  // namespace granular
