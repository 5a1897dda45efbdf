// The report's figures (report/steady_figures.hpp, report/html_report.hpp): every figure, one
// point per (case, S), values and bars as the runs give them, the paper's values drawn, trend
// verdicts that follow the data, bad input refused by name, and an HTML file that needs nothing
// outside itself.
#include "report/steady_figures.hpp"

#include <gtest/gtest.h>
#include <tinyxml2.h>

#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "report/html_report.hpp"
#include "tests/support/report_figures.hpp"

namespace granular::report {
namespace {

// Runs whose q/p follows f(case, S) + a seed's offset, the other descriptors simple lines.
template <class F>
std::vector<RunSteady> campaign(F&& qp, int seeds, double window_std = 0.004) {
  std::vector<RunSteady> runs;
  for (const ShapeCase c : {ShapeCase::A, ShapeCase::B})
    for (int i = 0; i < 10; ++i)
      for (int seed = 1; seed <= seeds; ++seed) {
        const double s = i / 10.0;
        const double offset = seeds > 1 ? 0.002 * (seed - (seeds + 1) / 2.0) : 0.0;
        RunSteady r;
        r.shape_case = c;
        r.size_span = s;
        r.seed = static_cast<std::uint64_t>(seed);
        r.run_id =
            std::string("run-") + to_string(c) + std::to_string(i) + "-" + std::to_string(seed);
        r.q_over_p = {qp(c, s) + offset, window_std};
        r.solid_fraction = {0.80 + 0.02 * s + offset, window_std};
        r.coordination = {3.0 - 0.3 * s + offset, 0.02};
        r.floating_fraction = {0.10 + 0.05 * s, 0.01};
        runs.push_back(r);
      }
  return runs;
}

// The XML elements of an SVG document with this class attribute.
std::vector<const tinyxml2::XMLElement*> by_class(const tinyxml2::XMLDocument& doc,
                                                  const std::string& cls) {
  std::vector<const tinyxml2::XMLElement*> out;
  std::vector<const tinyxml2::XMLElement*> stack{doc.RootElement()};
  while (!stack.empty()) {
    const tinyxml2::XMLElement* e = stack.back();
    stack.pop_back();
    const char* c = e->Attribute("class");
    if (c && cls == c) out.push_back(e);
    for (const tinyxml2::XMLElement* k = e->FirstChildElement(); k; k = k->NextSiblingElement())
      stack.push_back(k);
  }
  return out;
}

TEST(SteadyFigures, EveryFigureHasOnePointPerCaseAndSpanWithTheRunsValues) {
  const std::vector<RunSteady> runs =
      campaign([](ShapeCase c, double s) { return c == ShapeCase::A ? 0.5 - 0.1 * s : 0.42; }, 1);
  const std::vector<Figure> figures = steady_figures(runs);
  ASSERT_EQ(figures.size(), 4u);
  const std::vector<std::string> ids = {"solid_fraction", "q_over_p", "coordination",
                                        "floating_fraction"};
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const Figure& f = figures[k];
    EXPECT_EQ(f.id, ids[k]);
    ASSERT_EQ(f.points.size(), 20u) << f.id;
    // The CSV: a header and one line per point, the values as the runs gave them, every digit.
    std::istringstream csv(f.csv);
    std::string line;
    std::getline(csv, line);
    EXPECT_EQ(line, "case,size_span,runs,mean,error");
    int lines = 0;
    while (std::getline(csv, line)) {
      std::istringstream row(line);
      std::string c, s, n, mean, error;
      std::getline(row, c, ',');
      std::getline(row, s, ',');
      std::getline(row, n, ',');
      std::getline(row, mean, ',');
      std::getline(row, error, ',');
      const RunSteady* run = nullptr;
      for (const RunSteady& r : runs)
        if (to_string(r.shape_case) == c && std::abs(r.size_span - std::stod(s)) < 1e-9) run = &r;
      ASSERT_NE(run, nullptr) << line;
      const MeanStd want = k == 0   ? run->solid_fraction
                           : k == 1 ? run->q_over_p
                           : k == 2 ? run->coordination
                                    : run->floating_fraction;
      EXPECT_EQ(n, "1");
      EXPECT_EQ(std::stod(mean), want.mean) << f.id << ": " << line;
      EXPECT_EQ(std::stod(error), 2.0 * want.std) << f.id << ": " << line;  // one seed
      ++lines;
    }
    EXPECT_EQ(lines, 20) << f.id;
    // The picture: 10 markers per case at the points' values, a bar per point.
    tinyxml2::XMLDocument doc;
    ASSERT_EQ(doc.Parse(f.svg.c_str(), f.svg.size()), tinyxml2::XML_SUCCESS) << f.id;
    const auto markers = by_class(doc, "marker");
    ASSERT_EQ(markers.size(), 20u) << f.id;
    for (const auto* m : markers) {
      const int series = m->IntAttribute("data-series", -1);
      const double x = m->DoubleAttribute("data-x"), y = m->DoubleAttribute("data-y");
      bool found = false;
      for (const FigurePoint& p : f.points)
        found = found ||
                (p.series == series && std::abs(p.x - x) < 1e-6 && std::abs(p.mean - y) < 1e-6);
      EXPECT_TRUE(found) << f.id << ": marker " << x << ", " << y;
    }
    EXPECT_EQ(by_class(doc, "bar").size(), 20u) << f.id;
    EXPECT_EQ(by_class(doc, "reference").size(),
              f.references.empty() ? 0u : f.references.size() + 1)
        << f.id;  // and one in the legend
  }
  // The paper's values are drawn where the text gives them.
  const Figure& qp = figure(figures, "q_over_p");
  ASSERT_EQ(qp.references.size(), 2u);
  EXPECT_EQ(qp.references[0].x, 0.0);
  EXPECT_EQ(qp.references[0].y, 0.424);
  EXPECT_EQ(qp.references[1].x, 0.9);
  EXPECT_EQ(qp.references[1].y, 0.46);
}

TEST(SteadyFigures, SeveralSeedsAverageAndBarTwiceTheStandardError) {
  const std::vector<RunSteady> runs = campaign([](ShapeCase, double) { return 0.4; }, 3);
  const std::vector<Figure> figures = steady_figures(runs);
  const Figure& qp = figure(figures, "q_over_p");
  ASSERT_EQ(qp.points.size(), 20u);
  for (const FigurePoint& p : qp.points) {
    EXPECT_EQ(p.runs, 3);
    EXPECT_NEAR(p.mean, 0.4, 1e-12);
    // Offsets -0.002, 0, +0.002: standard deviation 0.002, standard error 0.002 / sqrt(3).
    EXPECT_NEAR(p.error, 2.0 * 0.002 / std::sqrt(3.0), 1e-12);
  }
  EXPECT_NE(qp.error_kind.find("standard error"), std::string::npos) << qp.error_kind;
  // The same run given twice counts once.
  std::vector<RunSteady> twice = runs;
  twice.insert(twice.end(), runs.begin(), runs.end());
  EXPECT_EQ(figure(steady_figures(twice), "q_over_p").points[0].runs, 3);
}

TEST(SteadyFigures, TrendVerdictsFollowTheData) {
  // Case A's q/p falls steeply, case B's rises: both as the paper says, with small bars.
  {
    const auto figures = steady_figures(campaign(
        [](ShapeCase c, double s) { return c == ShapeCase::A ? 0.5 - 0.1 * s : 0.424 + 0.04 * s; },
        1, 0.002));
    const Figure& qp = figure(figures, "q_over_p");
    EXPECT_EQ(trend(qp, "case A: q/p decreases").verdict, Verdict::Reproduced)
        << trend(qp, "case A: q/p decreases").detail;
    EXPECT_EQ(trend(qp, "case B: q/p barely increases").verdict, Verdict::Reproduced);
    EXPECT_EQ(trend(qp, "case B: q/p about 0.424").verdict, Verdict::Agrees);
    EXPECT_EQ(trend(qp, "case B: q/p about 0.46 ").verdict, Verdict::Agrees)
        << trend(qp, "case B: q/p about 0.46 ").detail;  // 0.424 + 0.036 = 0.460
    // Z falls in both cases: reproduced for A, contrary for B.
    const Figure& z = figure(figures, "coordination");
    EXPECT_EQ(trend(z, "case A").verdict, Verdict::Reproduced);
    EXPECT_EQ(trend(z, "case B").verdict, Verdict::Contrary);
  }
  // The same trend hidden in wide bars is not resolved; a value far off differs.
  {
    const auto figures = steady_figures(campaign(
        [](ShapeCase c, double s) { return c == ShapeCase::A ? 0.5 - 0.01 * s : 0.30; }, 1, 0.05));
    const Figure& qp = figure(figures, "q_over_p");
    EXPECT_EQ(trend(qp, "case A: q/p decreases").verdict, Verdict::NotResolved);
    EXPECT_EQ(trend(qp, "case B: q/p about 0.424").verdict, Verdict::Differs)
        << trend(qp, "case B: q/p about 0.424").detail;
  }
  // A parabola lowest at S = 0.4 is the paper's case-B solid fraction; one lowest at 0.9 has
  // its minimum elsewhere; an upside-down one is contrary.
  for (const double low : {0.4, 0.9}) {
    std::vector<RunSteady> runs = campaign([](ShapeCase, double) { return 0.4; }, 1);
    for (RunSteady& r : runs)
      r.solid_fraction = {0.80 + 0.1 * (r.size_span - low) * (r.size_span - low), 0.001};
    const std::vector<Figure> figures = steady_figures(runs);
    const TrendCheck& t = trend(figure(figures, "solid_fraction"), "case B: the solid fraction");
    EXPECT_EQ(t.verdict, low == 0.4 ? Verdict::Reproduced : Verdict::Differs) << t.detail;
  }
  {
    std::vector<RunSteady> runs = campaign([](ShapeCase, double) { return 0.4; }, 1);
    for (RunSteady& r : runs)
      r.solid_fraction = {0.80 - 0.1 * (r.size_span - 0.4) * (r.size_span - 0.4), 0.001};
    const std::vector<Figure> figures = steady_figures(runs);
    const TrendCheck& t = trend(figure(figures, "solid_fraction"), "case B: the solid fraction");
    EXPECT_EQ(t.verdict, Verdict::Contrary) << t.detail;
  }
}

// A steady window of one row has no spread, so its bar is zero: the fit then weighs the points
// alike and takes the error from their scatter, instead of trusting a zero bar.
TEST(SteadyFigures, ZeroBarsFallBackOnTheScatter) {
  auto qp_trend = [](double noise) {
    const auto figures = steady_figures(campaign(
        [noise](ShapeCase c, double s) {
          const double wiggle = noise * std::sin(37.0 * s + (c == ShapeCase::A ? 0.0 : 1.0));
          return c == ShapeCase::A ? 0.5 - 0.1 * s + wiggle : 0.42 + wiggle;
        },
        1, 0.0));
    return trend(figure(figures, "q_over_p"), "case A: q/p decreases");
  };
  EXPECT_EQ(qp_trend(0.001).verdict, Verdict::Reproduced) << qp_trend(0.001).detail;
  EXPECT_EQ(qp_trend(0.2).verdict, Verdict::NotResolved) << qp_trend(0.2).detail;
}

TEST(SteadyFigures, BadInputIsRefusedByName) {
  EXPECT_THROW(steady_figures({}), std::invalid_argument);
  std::vector<RunSteady> runs = campaign([](ShapeCase, double) { return 0.4; }, 1);
  runs[3].coordination.mean = std::nan("");
  try {
    steady_figures(runs);
    ADD_FAILURE() << "a NaN was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(runs[3].run_id), std::string::npos) << e.what();
  }
  runs = campaign([](ShapeCase, double) { return 0.4; }, 1);
  runs[0].shape_case = ShapeCase::Custom;
  EXPECT_THROW(steady_figures(runs), std::invalid_argument);
  runs = campaign([](ShapeCase, double) { return 0.4; }, 1);
  runs[2].size_span = std::nan("");
  try {
    steady_figures(runs);
    ADD_FAILURE() << "a NaN size span was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(runs[2].run_id), std::string::npos) << e.what();
  }
  // Two different runs at one (case, S, seed), e.g. a reduced and a full study: refused, naming
  // both.
  runs = campaign([](ShapeCase, double) { return 0.4; }, 1);
  runs.push_back(runs[5]);
  runs.back().run_id = "run-other";
  try {
    steady_figures(runs);
    ADD_FAILURE() << "two runs at one case, S and seed accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(runs[5].run_id), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("run-other"), std::string::npos) << e.what();
  }
  EXPECT_THROW(xy_plot_svg({}, {}, {}), std::invalid_argument);
  EXPECT_THROW(xy_plot_svg({{"a", {{0.0, 1.0, -1.0}}}}, {}, {}), std::invalid_argument);
}

TEST(HtmlReport, HoldsEveryFigureAndNeedsNothingOutsideItsFolder) {
  const auto figures =
      steady_figures(campaign([](ShapeCase, double s) { return 0.42 + 0.01 * s; }, 2));
  ReportContext context;
  context.title = "campaign <reduced> & co";
  context.studies = {"st-1 \"case A\"", "st-2 \"case B\""};
  context.settings = {"300 grains, I 0.01"};
  const std::string html = report_html(context, figures);
  EXPECT_NE(html.find("campaign &lt;reduced&gt; &amp; co"), std::string::npos);
  for (const Figure& f : figures) {
    EXPECT_NE(html.find("<figure id=\"" + f.id + "\">"), std::string::npos) << f.id;
    EXPECT_NE(html.find("href=\"" + f.id + ".csv\""), std::string::npos) << f.id;
    for (const TrendCheck& t : f.trends)
      EXPECT_NE(html.find(t.detail), std::string::npos) << t.detail;
  }
  // Four inline pictures, and no script, stylesheet, image or font fetched from anywhere.
  std::size_t count = 0;
  for (std::size_t at = html.find("<svg"); at != std::string::npos; at = html.find("<svg", at + 1))
    ++count;
  EXPECT_EQ(count, 4u);
  for (const char* outside : {"<script", "<link", "<img", "src=", "url(", "@import"})
    EXPECT_EQ(html.find(outside), std::string::npos) << outside;
}

TEST(HtmlReport, AFigureOfOnlyATableHasNoPictureAndEscapedCells) {
  Figure table;
  table.id = "only_table";
  table.title = "A table <alone>";
  table.section = "Tables & pictures";
  table.table_header = {"a<b", "c & d"};
  table.table_rows = {{"x \"y\"", "1 < 2"}, {"it's", "3 > 2"}};
  table.csv = "a,b\n1,2\n";
  Figure drawn;
  drawn.id = "drawn";
  drawn.title = "A picture";
  drawn.section = "Tables & pictures";
  drawn.series = {{"case A", "A"}};
  drawn.points = {{0, 0.1, 1, 0.4, 0.01}, {0, 0.2, 1, 0.5, 0.01}};
  draw_xy(drawn);
  ASSERT_FALSE(drawn.svg.empty());
  Figure both = drawn;
  both.id = "both";
  both.table_header = {"h"};
  both.table_rows = {{"v"}};
  const std::string html = report_html(ReportContext{}, {table, drawn, both});

  const auto part = [&](const std::string& id) {
    const std::size_t at = html.find("<figure id=\"" + id + "\">");
    EXPECT_NE(at, std::string::npos) << id;
    if (at == std::string::npos) return std::string();
    return html.substr(at, html.find("</figure>", at) - at);
  };
  const std::string t = part("only_table");
  EXPECT_EQ(t.find("<svg"), std::string::npos) << t;
  EXPECT_NE(t.find("<table class=\"data\">\n<tr><th>a&lt;b</th><th>c &amp; d</th></tr>\n"
                   "<tr><td>x \"y\"</td><td>1 &lt; 2</td></tr>\n"
                   "<tr><td>it's</td><td>3 &gt; 2</td></tr>\n</table>\n"),
            std::string::npos)
      << t;
  EXPECT_NE(t.find("<figcaption>A table &lt;alone&gt;."), std::string::npos) << t;
  EXPECT_NE(t.find("href=\"only_table.csv\""), std::string::npos) << t;
  EXPECT_EQ(t.find("1 < 2"), std::string::npos) << "unescaped";

  // The picture still inline, no table under it.
  const std::string d = part("drawn");
  EXPECT_NE(d.find("<svg"), std::string::npos);
  EXPECT_EQ(d.find("<?xml"), std::string::npos) << "the SVG inline, without its declaration";
  EXPECT_EQ(d.find("<table"), std::string::npos);
  // Both: the picture, then the table.
  const std::string b = part("both");
  const std::size_t svg = b.find("<svg"), tab = b.find("<table class=\"data\">");
  ASSERT_NE(svg, std::string::npos);
  ASSERT_NE(tab, std::string::npos);
  EXPECT_LT(svg, tab);
  EXPECT_LT(b.find("</svg>"), tab);
  EXPECT_NE(b.find("<tr><th>h</th></tr>\n<tr><td>v</td></tr>\n</table>"), std::string::npos);

  std::size_t svgs = 0, tables = 0;
  for (std::size_t at = html.find("<svg"); at != std::string::npos; at = html.find("<svg", at + 1))
    ++svgs;
  for (std::size_t at = html.find("<table class=\"data\">"); at != std::string::npos;
       at = html.find("<table class=\"data\">", at + 1))
    ++tables;
  EXPECT_EQ(svgs, 2u);
  EXPECT_EQ(tables, 2u);
  // One heading for the three.
  EXPECT_EQ(html.find("<h2>Tables &amp; pictures</h2>"),
            html.rfind("<h2>Tables &amp; pictures</h2>"));
}

}  // namespace
}  // namespace granular::report
