// The pieces of the time-versus-error harness (bench/accuracy_sweep.cpp): the steady-window
// statistics with their block standard error, the Pareto front, and the plot as valid SVG.
#include <gtest/gtest.h>
#include <tinyxml2.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench/steady_window.hpp"
#include "picture/pareto_plot.hpp"

namespace granular::bench {
namespace {

TEST(SteadyWindow, MeanStdAndBlockStandardErrorByHand) {
  // Blocks of two: means 1, 2, 3, 4 -> their standard deviation sqrt(5/3), error / sqrt(4).
  const std::vector<double> v{0.5, 1.5, 2.0, 2.0, 3.0, 3.0, 3.5, 4.5};
  const WindowStat s = window_stat_of(v, 4);
  EXPECT_EQ(s.rows, 8);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  double var = 0.0;
  for (double x : v)
    var += (x - 2.5) * (x - 2.5);
  EXPECT_NEAR(s.std, std::sqrt(var / 7.0), 1e-12);
  EXPECT_NEAR(s.standard_error, std::sqrt(5.0 / 3.0) / 2.0, 1e-12);
  const WindowStat flat = window_stat_of(std::vector<double>(12, 0.7), 4);
  EXPECT_NEAR(flat.mean, 0.7, 1e-15);
  EXPECT_NEAR(flat.std, 0.0, 1e-15);
  EXPECT_NEAR(flat.standard_error, 0.0, 1e-15);
  EXPECT_THROW(window_stat_of(std::vector<double>(7, 1.0), 4), std::invalid_argument);
  EXPECT_THROW(window_stat_of(v, 1), std::invalid_argument);
}

TEST(SteadyWindow, SelectsTheRowsOfTheStrainWindow) {
  std::vector<SeriesRow> rows;
  for (int i = 0; i <= 20; ++i) {
    SeriesRow r;
    r.strain = 0.05 * i;
    r.q_over_p = i < 10 ? 100.0 : 0.4;  // the transient must stay out of the window
    rows.push_back(r);
  }
  const WindowStat s = window_stat(rows, 0.5, 1.0, [](const SeriesRow& r) { return r.q_over_p; });
  EXPECT_EQ(s.rows, 11);
  EXPECT_DOUBLE_EQ(s.mean, 0.4);
}

TEST(Pareto, FrontHoldsThePointsNoOtherBeatsOnBothWithinTheirSeries) {
  std::vector<ParetoPoint> p{
      {"fast, coarse", 0, 1.0, 0.1, 0.0, false},   {"slow, fine", 0, 10.0, 0.001, 0.0, false},
      {"dominated", 0, 5.0, 0.2, 0.0, false},      {"middle", 0, 3.0, 0.01, 0.0, false},
      {"other series", 1, 100.0, 1.0, 0.0, false}, {"tie in time", 0, 3.0, 0.02, 0.0, false}};
  mark_front(p);
  EXPECT_TRUE(p[0].on_front);
  EXPECT_TRUE(p[1].on_front);
  EXPECT_FALSE(p[2].on_front);
  EXPECT_TRUE(p[3].on_front);
  EXPECT_TRUE(p[4].on_front);   // alone in its series
  EXPECT_FALSE(p[5].on_front);  // as fast as "middle" and less accurate
}

TEST(Pareto, PlotIsValidSvgWithAMarkPerPoint) {
  std::vector<ParetoPoint> p{{"a", 0, 2.0, 0.05, 0.01, false},
                             {"b", 0, 20.0, 0.0, 0.0, false},  // an exact match: drawn at the axis
                             {"c", 1, 7.0, 0.003, 0.002, false}};
  mark_front(p);
  const std::string doc =
      pareto_svg(p, {"title <&>", "time", "error", {"case A", "case B"}, {0.02, 0.01}});
  tinyxml2::XMLDocument xml;
  ASSERT_EQ(xml.Parse(doc.c_str()), tinyxml2::XML_SUCCESS) << doc.substr(0, 300);
  int circles = 0, titled = 0;
  for (auto* e = xml.RootElement()->FirstChildElement(); e; e = e->NextSiblingElement())
    if (std::string(e->Name()) == "circle") {
      ++circles;
      if (e->FirstChildElement("title")) ++titled;
    }
  EXPECT_EQ(titled, 3);       // one mark per point, named by its setting
  EXPECT_EQ(circles, 3 + 2);  // and one per series in the legend
  p[0].time = 0.0;
  EXPECT_THROW(pareto_svg(p, {}), std::invalid_argument);
  EXPECT_THROW(pareto_svg({}, {}), std::invalid_argument);
}

}  // namespace
}  // namespace granular::bench
