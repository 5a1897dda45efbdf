// The report's microstructure figures (report/microstructure_figures.hpp) and the trend checks
// they use (report/trend_check.hpp): every figure of both cases, one point per place with the
// runs' values, directions averaged as axes, the paper's statements judged by the data, bad
// input refused by name.
#include "report/microstructure_figures.hpp"

#include <gtest/gtest.h>
#include <tinyxml2.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "report/trend_check.hpp"
#include "tests/support/csv_rows.hpp"
#include "tests/support/report_figures.hpp"

namespace granular::report {
namespace {

constexpr double kRad = std::numbers::pi / 180.0;

// What a synthetic run holds, as functions of (case 0/1, S, seed).
struct Shape {
  std::function<double(int, double, double)> class_z = [](int, double, double lambda) {
    return 3.0 + lambda;
  };
  std::function<double(int, double)> a_branch = [](int, double s) { return 0.1 + 0.1 * s; };
  double theta_branch_deg = 135.0;
  double orientation_deg = 25.0;
  double root_ratio = 1.01, sum_ratio = 1.4;
};

RunMicro micro(int c, double s, int seed, const Shape& shape, double window_std = 0.001) {
  RunMicro r;
  r.shape_case = c == 0 ? ShapeCase::A : ShapeCase::B;
  r.size_span = s;
  r.seed = static_cast<std::uint64_t>(seed);
  r.run_id = "run-" + std::string(c == 0 ? "A" : "B") + std::to_string(int(std::lround(s * 10))) +
             "-" + std::to_string(seed);
  const double offset = 0.001 * (seed - 1);
  r.q_over_p = {0.4 + offset, window_std};
  r.q_over_p_root = {0.4 * shape.root_ratio + offset, window_std};
  r.q_over_p_sum = {0.4 * shape.sum_ratio + offset, window_std};
  r.a_branch = {shape.a_branch(c, s) + offset, window_std};
  r.a_radial = {0.3 + offset, window_std};
  r.a_orthoradial = {0.6 + offset, window_std};
  r.a_length = {c == 0 ? 0.05 + 0.1 * s : 0.15 - 0.1 * s, window_std};
  r.theta_branch = {shape.theta_branch_deg * kRad, 0.01};
  r.theta_radial = {135.0 * kRad, 0.01};
  r.theta_orthoradial = {130.0 * kRad, 0.01};
  r.theta_length = {40.0 * kRad, 0.01};
  r.orientation = {shape.orientation_deg * kRad, 0.01};
  for (int k = 0; k < 4; ++k) {
    ClassSteady cl;
    cl.lambda_low = 1.0 + k;
    cl.lambda_high = 2.0 + k;
    const double lambda = 1.5 + k;
    cl.coordination = {shape.class_z(c, s, lambda) + offset, 0.01 + 0.001 * k};
    cl.floating_fraction = {
        c == 0 ? 0.3 - 0.05 * lambda : (s < 0.5 ? 0.05 * lambda : 0.3 - 0.05 * lambda), 0.002};
    cl.q_over_p = {0.1 + 0.01 * k, 0.001};
    r.classes.push_back(cl);
  }
  for (PolarSteady* p : {&r.branch, &r.radial_force, &r.orthoradial_force, &r.length}) {
    p->values.assign(12, 0.0);
    for (int k = 0; k < 12; ++k)
      p->values[std::size_t(k)] =
          1.0 + 0.2 * std::cos(2.0 * ((k + 0.5) * std::numbers::pi / 12 - 2.3));
    p->mean = 1.0;
    p->a = 0.2;
    p->theta = 2.3;
  }
  for (int f = 0; f <= 10; ++f)
    // Each seed's frame a few steps off the strain of another's, as checkpoints fall.
    r.orientation_history.push_back(
        {0.1 * f + 1e-5 * (seed - 1), (shape.orientation_deg - 20.0 + 2.0 * f) * kRad});
  return r;
}

std::vector<RunMicro> campaign(const Shape& shape, int seeds, double window_std = 0.001) {
  std::vector<RunMicro> runs;
  for (int c = 0; c < 2; ++c)
    for (int i = 0; i < 10; ++i)
      for (int seed = 1; seed <= seeds; ++seed)
        runs.push_back(micro(c, i / 10.0, seed, shape, window_std));
  return runs;
}

using granular::testing::csv_rows;

int count_class(const tinyxml2::XMLElement* e, const std::string& cls) {
  int n = 0;
  const char* c = e->Attribute("class");
  if (c && cls == c) ++n;
  for (const tinyxml2::XMLElement* k = e->FirstChildElement(); k; k = k->NextSiblingElement())
    n += count_class(k, cls);
  return n;
}

TEST(MicrostructureFigures, EveryFigureOfBothCasesWithOnePointPerPlace) {
  const std::vector<RunMicro> runs = campaign(Shape{}, 1);
  const std::vector<Figure> figures = microstructure_figures(runs);
  std::set<std::string> ids;
  for (const Figure& f : figures) {
    EXPECT_TRUE(ids.insert(f.id).second) << f.id;
    EXPECT_FALSE(f.section.empty()) << f.id;
    tinyxml2::XMLDocument doc;
    ASSERT_EQ(doc.Parse(f.svg.c_str(), f.svg.size()), tinyxml2::XML_SUCCESS) << f.id;
  }
  for (const char* n : {"A", "B"})
    for (const char* stem :
         {"coordination_by_class_", "floating_by_class_", "polar_branches_", "polar_radial_force_",
          "polar_orthoradial_force_", "polar_length_", "anisotropies_", "directions_",
          "class_strength_", "orientation_strain_"})
      EXPECT_TRUE(ids.count(std::string(stem) + n)) << stem << n;
  EXPECT_TRUE(ids.count("q_over_p_predictions"));
  EXPECT_TRUE(ids.count("orientation"));
  EXPECT_EQ(figures.size(), 22u);

  // By class: 10 spans x 4 classes, the CSV the runs' values to the bit (one seed: the bar is
  // twice the window's deviation).
  const Figure& z = figure(figures, "coordination_by_class_A");
  ASSERT_EQ(z.points.size(), 40u);
  ASSERT_EQ(z.series.size(), 10u);
  const auto rows = csv_rows(z.csv);
  ASSERT_EQ(rows.size(), 41u);
  EXPECT_EQ(rows[0], (std::vector<std::string>{"size_span", "lambda", "runs", "mean", "error"}));
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const double s = std::stod(rows[i][0]), lambda = std::stod(rows[i][1]);
    const RunMicro* run = nullptr;
    for (const RunMicro& r : runs)
      if (r.shape_case == ShapeCase::A && std::abs(r.size_span - s) < 1e-9) run = &r;
    ASSERT_NE(run, nullptr);
    const ClassSteady& c = run->classes[std::size_t(std::lround(lambda - 1.5))];
    EXPECT_EQ(std::stod(rows[i][3]), c.coordination.mean) << z.csv;
    EXPECT_EQ(std::stod(rows[i][4]), 2.0 * c.coordination.std) << z.csv;
  }
  // Against S: 4 series x 10 spans; the prediction figure 3 series per case.
  EXPECT_EQ(figure(figures, "anisotropies_B").points.size(), 40u);
  EXPECT_EQ(figure(figures, "directions_A").points.size(), 40u);
  EXPECT_EQ(figure(figures, "q_over_p_predictions").points.size(), 60u);
  EXPECT_EQ(figure(figures, "q_over_p_predictions").series.size(), 6u);
  EXPECT_EQ(figure(figures, "class_strength_A").points.size(), 40u);
  EXPECT_EQ(figure(figures, "orientation").points.size(), 20u);
  EXPECT_EQ(figure(figures, "orientation_strain_B").points.size(), 110u);
  // The anisotropy CSV holds a_B of each run.
  int a_b_rows = 0;
  for (const auto& row : csv_rows(figure(figures, "anisotropies_A").csv))
    if (row[0] == "a_B") {
      ++a_b_rows;
      const double s = std::stod(row[1]);
      EXPECT_EQ(std::stod(row[3]), micro(0, std::round(s * 10) / 10, 1, Shape{}).a_branch.mean)
          << row[1];
    }
  EXPECT_EQ(a_b_rows, 10);
  // A polar figure: four spans drawn (nearest 0, 0.3, 0.6, 0.9), 12 bins each in the CSV.
  const Figure& polar = figure(figures, "polar_branches_A");
  tinyxml2::XMLDocument doc;
  ASSERT_EQ(doc.Parse(polar.svg.c_str()), tinyxml2::XML_SUCCESS);
  EXPECT_EQ(count_class(doc.RootElement(), "data"), 4);
  const auto polar_rows = csv_rows(polar.csv);
  ASSERT_EQ(polar_rows.size(), 1u + 4u * 12u);
  std::set<std::string> spans;
  for (std::size_t i = 1; i < polar_rows.size(); ++i) {
    spans.insert(polar_rows[i][0]);
    EXPECT_NEAR(std::stod(polar_rows[i][6]), 2.3 / kRad, 1e-9);  // the fits' direction, degrees
  }
  EXPECT_EQ(spans, (std::set<std::string>{"0.00", "0.30", "0.60", "0.90"}));
}

TEST(MicrostructureFigures, SeveralSeedsAverageAndDirectionsAverageAsAxes) {
  // theta_B of 179 and 1 degrees are the same axis, 1 degree either side of 180.
  std::vector<RunMicro> runs = campaign(Shape{}, 2);
  for (RunMicro& r : runs)
    r.theta_branch = {(r.seed == 1 ? 179.0 : 1.0) * kRad, 0.0};
  const std::vector<Figure> figures = microstructure_figures(runs);
  const Figure& d = figure(figures, "directions_A");
  for (const FigurePoint& p : d.points)
    if (p.series == 0) {
      EXPECT_EQ(p.runs, 2);
      EXPECT_NEAR(p.mean, 180.0, 1e-9);
      EXPECT_NEAR(p.error, 2.0 * 1.0, 1e-9);  // deviations +-1: standard error 1
    }
  // The class values: mean of the seeds, twice the standard error.
  const Figure& z = figure(figures, "coordination_by_class_B");
  for (const FigurePoint& p : z.points) {
    EXPECT_EQ(p.runs, 2);
    EXPECT_NEAR(p.error, 2.0 * 0.0005, 1e-12);  // offsets 0 and 0.001
  }
  EXPECT_NE(z.error_kind.find("standard error"), std::string::npos);
  // The seeds' frames at one strain make one point.
  const Figure& o = figure(figures, "orientation_strain_A");
  EXPECT_EQ(o.points.size(), 110u);
  for (const FigurePoint& p : o.points)
    EXPECT_EQ(p.runs, 2) << p.x;
}

TEST(MicrostructureFigures, VerdictsFollowTheData) {
  {
    // Case A: Z_lambda rises to 13 in the top class; case B above S = 0.6 peaks at 2.5 with 5.
    Shape shape;
    shape.class_z = [](int c, double s, double lambda) {
      if (c == 0) return 3.0 + (lambda - 1.5) * 10.0 / 3.0;  // 3 ... 13
      if (s > 0.6) return 5.0 - 0.5 * (lambda - 2.5) * (lambda - 2.5);
      return 3.0 + lambda;
    };
    const auto figures = microstructure_figures(campaign(shape, 1));
    const Figure& za = figure(figures, "coordination_by_class_A");
    EXPECT_EQ(trend(za, "case A, S = 0.90: Z_lambda increases").verdict, Verdict::Reproduced);
    EXPECT_EQ(trend(za, "case A, S = 0.90: about 13").verdict, Verdict::Agrees)
        << trend(za, "case A, S = 0.90: about 13").detail;
    const Figure& zb = figure(figures, "coordination_by_class_B");
    for (const char* s : {"0.70", "0.80", "0.90"}) {
      EXPECT_EQ(trend(zb, std::string("case B, S = ") + s + ": the most connected").verdict,
                Verdict::Reproduced)
          << trend(zb, std::string("case B, S = ") + s + ": the most connected").detail;
      EXPECT_EQ(trend(zb, std::string("case B, S = ") + s + ": about 5").verdict, Verdict::Agrees);
    }
    EXPECT_EQ(zb.trends.size(), 6u);  // S = 0.7, 0.8 and 0.9 only
    // c0 by class follows the synthetic data: A falls with lambda; B rises at S = 0.1, falls at
    // 0.9.
    const Figure& ca = figure(figures, "floating_by_class_A");
    EXPECT_EQ(trend(ca, "case A").verdict, Verdict::Reproduced);
    const Figure& cb = figure(figures, "floating_by_class_B");
    EXPECT_EQ(trend(cb, "case B, S = 0.10").verdict, Verdict::Reproduced);
    EXPECT_EQ(trend(cb, "case B, S = 0.90").verdict, Verdict::Reproduced);
    // Anisotropies as the paper's, small bars.
    const Figure& aa = figure(figures, "anisotropies_A");
    EXPECT_EQ(trend(aa, "case A: a_B increases").verdict, Verdict::Reproduced);
    EXPECT_EQ(trend(aa, "case A: a_fn").verdict, Verdict::Reproduced)
        << trend(aa, "case A: a_fn").detail;
    EXPECT_EQ(trend(aa, "case A: a_l increases").verdict, Verdict::Reproduced);
    const Figure& ab = figure(figures, "anisotropies_B");
    EXPECT_EQ(trend(ab, "case B: a_l decreases").verdict, Verdict::Reproduced);
    EXPECT_EQ(trend(ab, "case B: a_B is roughly constant").verdict, Verdict::Contrary)
        << "a_B rises by 0.09 in the synthetic data";
    // The predictions: the root within 1 %, the sum 40 % off.
    const Figure& qp = figure(figures, "q_over_p_predictions");
    EXPECT_EQ(trend(qp, "case A: the root").verdict, Verdict::Reproduced)
        << trend(qp, "case A: the root").detail;
    EXPECT_EQ(trend(qp, "case B: the sum").verdict, Verdict::Reproduced);
    // Orientation 25 degrees; directions at the paper's 135.
    const Figure& o = figure(figures, "orientation");
    EXPECT_EQ(trend(o, "case A").verdict, Verdict::Agrees) << trend(o, "case A").detail;
    const Figure& da = figure(figures, "directions_A");
    EXPECT_EQ(trend(da, "case A: theta_B about 135").verdict, Verdict::Agrees)
        << trend(da, "case A: theta_B about 135").detail;
    EXPECT_EQ(trend(da, "case A: theta_B about 180").verdict, Verdict::Differs);
    EXPECT_EQ(trend(figure(figures, "directions_B"), "case B: theta_B stays").verdict,
              Verdict::Agrees);
  }
  {
    // The other way: case A's Z_lambda falls, case B's peaks at the top class, the predictions
    // swapped, the grains at 60 degrees.
    Shape shape;
    shape.class_z = [](int c, double, double lambda) {
      return c == 0 ? 10.0 - lambda : 5.0 - 0.5 * (lambda - 4.5) * (lambda - 4.5);
    };
    shape.root_ratio = 1.4;
    shape.sum_ratio = 1.01;
    shape.orientation_deg = 60.0;
    shape.theta_branch_deg = 100.0;
    const auto figures = microstructure_figures(campaign(shape, 1));
    EXPECT_EQ(
        trend(figure(figures, "coordination_by_class_A"), "case A, S = 0.90: Z_lambda").verdict,
        Verdict::Contrary);
    const TrendCheck& peak =
        trend(figure(figures, "coordination_by_class_B"), "case B, S = 0.90: the most connected");
    EXPECT_EQ(peak.verdict, Verdict::Differs) << peak.detail;
    const Figure& qp = figure(figures, "q_over_p_predictions");
    EXPECT_EQ(trend(qp, "case A: the root").verdict, Verdict::Contrary);
    EXPECT_EQ(trend(qp, "case A: the sum").verdict, Verdict::Contrary);
    EXPECT_EQ(trend(figure(figures, "orientation"), "case B").verdict, Verdict::Differs);
    EXPECT_EQ(trend(figure(figures, "directions_B"), "case B: theta_B stays").verdict,
              Verdict::Differs);
  }
}

TEST(MicrostructureFigures, OneCaseHasOnlyItsOwnFigures) {
  std::vector<RunMicro> runs;
  for (int i = 0; i < 10; ++i)
    runs.push_back(micro(0, i / 10.0, 1, Shape{}));
  const auto figures = microstructure_figures(runs);
  for (const Figure& f : figures)
    EXPECT_EQ(f.id.find("_B"), std::string::npos) << f.id;
  EXPECT_EQ(figure(figures, "q_over_p_predictions").series.size(), 3u);
}

TEST(MicrostructureFigures, BadInputIsRefusedByName) {
  EXPECT_THROW(microstructure_figures({}), std::invalid_argument);
  const auto refused = [](std::vector<RunMicro> runs, const std::string& name) {
    try {
      microstructure_figures(runs);
      ADD_FAILURE() << "accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  };
  std::vector<RunMicro> runs = campaign(Shape{}, 1);
  runs[4].a_radial.mean = std::nan("");
  refused(runs, runs[4].run_id);
  runs = campaign(Shape{}, 2);
  runs[7].branch.values.resize(6);
  refused(runs, runs[7].run_id);
  runs = campaign(Shape{}, 1);
  runs[2].q_over_p.mean = 0.0;
  refused(runs, runs[2].run_id);
  runs = campaign(Shape{}, 1);
  runs.push_back(runs[3]);
  runs.back().run_id = "run-other";
  refused(runs, "run-other");
}

// The checks on their own, on hand-made points.
TEST(TrendCheck, ConstantBetweenAndMaximumFollowThePoints) {
  const auto line = [](double slope, double bar) {
    std::vector<FigurePoint> pts;
    for (int i = 0; i < 10; ++i)
      pts.push_back({0, i / 10.0, 1, 1.0 + slope * i / 10.0, bar});
    return pts;
  };
  const Claim flat{.kind = Claim::Constant, .series = 0, .text = "flat"};
  EXPECT_EQ(check(flat, line(0.0, 0.01)).verdict, Verdict::Reproduced);
  EXPECT_EQ(check(flat, line(0.5, 0.01)).verdict, Verdict::Contrary);
  EXPECT_EQ(check(flat, line(0.0, 0.5)).verdict, Verdict::NotResolved)
      << check(flat, line(0.0, 0.5)).detail;
  // Only the points in [x_from, x_to].
  std::vector<FigurePoint> bent = line(0.0, 0.01);
  for (FigurePoint& p : bent)
    if (p.x > 0.7) p.mean += 1.0;
  EXPECT_EQ(check(flat, bent).verdict, Verdict::Contrary);
  Claim upto = flat;
  upto.x_to = 0.7;
  EXPECT_EQ(check(upto, bent).verdict, Verdict::Reproduced) << check(upto, bent).detail;

  const Claim between{.kind = Claim::Between, .series = 0, .value = 0.9, .text = "in", .high = 1.2};
  EXPECT_EQ(check(between, line(0.0, 0.01)).verdict, Verdict::Agrees);
  const TrendCheck out = check(between, line(1.0, 0.01));
  EXPECT_EQ(out.verdict, Verdict::Differs);
  EXPECT_NE(out.detail.find("at 0.90"), std::string::npos) << out.detail;

  std::vector<FigurePoint> hump;
  for (int i = 0; i < 8; ++i) {
    const double x = 1.0 + 0.5 * i;
    hump.push_back({0, x, 1, 5.0 - (x - 2.5) * (x - 2.5), 0.02});
  }
  Claim peak{.kind = Claim::MaximumNear, .series = 0, .at = 2.5, .text = "peak", .near = 0.5};
  EXPECT_EQ(check(peak, hump).verdict, Verdict::Reproduced) << check(peak, hump).detail;
  peak.at = 4.0;
  EXPECT_EQ(check(peak, hump).verdict, Verdict::Differs);
  peak.kind = Claim::MinimumNear;
  EXPECT_EQ(check(peak, hump).verdict, Verdict::Contrary);
  // Another series' points are not this claim's.
  peak.series = 1;
  EXPECT_EQ(check(peak, hump).verdict, Verdict::NotResolved);
}

}  // namespace
}  // namespace granular::report
