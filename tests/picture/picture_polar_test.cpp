// Polar plots of angular distributions: the SVG parses, the fit curve passes through the fit's
// formula, the data through the values, negative values are drawn at their magnitude and
// marked, and bad input is refused by name.
#include <gtest/gtest.h>
#include <tinyxml2.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "picture/polar_plot.hpp"

namespace granular {
namespace {

constexpr double kPi = 3.14159265358979323846;

using Element = tinyxml2::XMLElement;

bool has_class(const Element* e, const std::string& cls) {
  const char* a = e->Attribute("class");
  if (!a) return false;
  std::istringstream words(a);
  for (std::string w; words >> w;)
    if (w == cls) return true;
  return false;
}

void collect(const Element* e, std::vector<const Element*>& out) {
  for (const Element* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
    out.push_back(c);
    collect(c, out);
  }
}

struct Point {
  double x, y;
};

// The points of path data made of M, L and Z commands.
std::vector<Point> path_points(const char* d) {
  std::vector<double> numbers;
  for (const char* p = d; *p;) {
    if (std::isalpha(static_cast<unsigned char>(*p)) || *p == ' ' || *p == ',') {
      EXPECT_TRUE(*p == 'M' || *p == 'L' || *p == 'Z' || *p == ' ' || *p == ',') << *p;
      ++p;
      continue;
    }
    char* end = nullptr;
    numbers.push_back(std::strtod(p, &end));
    EXPECT_NE(end, p) << p;
    if (end == p) break;
    p = end;
  }
  EXPECT_EQ(numbers.size() % 2, 0u);
  std::vector<Point> points;
  for (std::size_t i = 0; i + 1 < numbers.size(); i += 2)
    points.push_back({numbers[i], numbers[i + 1]});
  return points;
}

struct Plot {
  tinyxml2::XMLDocument xml;
  std::vector<const Element*> all;
  double cx = 0, cy = 0, scale = 0;  // the pole and pixels per unit of value

  explicit Plot(const std::string& doc) {
    const tinyxml2::XMLError error = xml.Parse(doc.c_str(), doc.size());
    EXPECT_EQ(error, tinyxml2::XML_SUCCESS) << xml.ErrorStr();
    if (error != tinyxml2::XML_SUCCESS) return;
    const Element* root = xml.RootElement();
    EXPECT_STREQ(root->Name(), "svg");
    EXPECT_STREQ(root->Attribute("xmlns"), "http://www.w3.org/2000/svg");
    EXPECT_NE(root->Attribute("viewBox"), nullptr);
    collect(root, all);
    // The spokes start at the pole; a grid circle (half circle without the mirror, a path
    // from (cx - r, cy)) gives the radial scale.
    for (const Element* e : all) {
      if (has_class(e, "spoke")) {
        cx = e->DoubleAttribute("x1");
        cy = e->DoubleAttribute("y1");
      }
    }
    for (const Element* e : all) {
      if (!has_class(e, "grid")) continue;
      const double v = e->DoubleAttribute("data-value");
      if (std::string(e->Name()) == "circle") {
        EXPECT_EQ(e->DoubleAttribute("cx"), cx);
        EXPECT_EQ(e->DoubleAttribute("cy"), cy);
        scale = e->DoubleAttribute("r") / v;
      } else {
        double x0 = 0;
        EXPECT_EQ(std::sscanf(e->Attribute("d"), "M%lf", &x0), 1) << e->Attribute("d");
        scale = (cx - x0) / v;
      }
    }
  }
  std::vector<const Element*> with(const std::string& cls, int series = -1) const {
    std::vector<const Element*> out;
    for (const Element* e : all)
      if (has_class(e, cls) && (series < 0 || e->IntAttribute("data-series", -1) == series))
        out.push_back(e);
    return out;
  }
  // (theta in [0, 2 pi), r in value units) of a picture point.
  std::pair<double, double> polar(const Point& p) const {
    double theta = std::atan2(cy - p.y, p.x - cx);
    if (theta < 0) theta += 2 * kPi;
    return {theta, std::hypot(p.x - cx, p.y - cy) / scale};
  }
};

double fit(const PolarSeries& s, double theta) {
  const double u = 2 * (theta - s.theta);
  return s.sine_form ? -s.mean * s.a * std::sin(u) : s.mean * (1 + s.a * std::cos(u));
}

// How far a drawn point may be off f(theta) after rounding its coordinates to 0.01 px: up to
// 0.005 sqrt 2 px along the radius, and as much across it, which moves theta by that over the
// radius in pixels and f by its slope times that.
double rounding_tolerance(const PolarSeries& s, double theta, double r, double scale) {
  const double eps = 0.0075;  // px, with some slack
  const double u = 2 * (theta - s.theta);
  const double slope = 2 * s.mean * s.a * (s.sine_form ? std::cos(u) : std::sin(u));
  return eps / scale + std::abs(slope) * eps / std::max(r * scale, eps);
}

PolarSeries known(std::size_t bins, double mean, double a, double theta0, bool sine = false) {
  PolarSeries s;
  s.label = sine ? "<f_t>" : "P_B";
  s.mean = mean, s.a = a, s.theta = theta0, s.sine_form = sine;
  for (std::size_t k = 0; k < bins; ++k)
    s.values.push_back(fit(s, (double(k) + 0.5) * kPi / double(bins)) * 1.05);
  return s;
}

TEST(PolarPlot, FitCurvePassesThroughTheFormula) {
  const PolarSeries s = known(18, 0.35, 0.4, 0.9);
  Plot plot(polar_plot_svg({s}));
  ASSERT_GT(plot.scale, 0.0);
  const auto fits = plot.with("fit", 0);
  ASSERT_EQ(fits.size(), 1u);  // positive everywhere: one piece
  const auto points = path_points(fits[0]->Attribute("d"));
  EXPECT_GE(points.size(), 361u);  // smooth: a point per degree over the full turn
  double covered = 0;
  for (const Point& p : points) {
    const auto [theta, r] = plot.polar(p);
    EXPECT_NEAR(r, fit(s, theta), rounding_tolerance(s, theta, r, plot.scale)) << theta;
    covered = std::max(covered, theta);
  }
  EXPECT_GT(covered, 2 * kPi - 0.02);  // the mirror: theta + pi too
  // The fit's extremes are at theta0 and theta0 + pi/2 (and + pi).
  const double r_max = 0.35 * 1.4, r_min = 0.35 * 0.6;
  double lo = 1e9, hi = 0;
  for (const Point& p : points) {
    lo = std::min(lo, plot.polar(p).second);
    hi = std::max(hi, plot.polar(p).second);
  }
  EXPECT_NEAR(hi, r_max, 1e-3);
  EXPECT_NEAR(lo, r_min, 1e-3);
}

TEST(PolarPlot, DataPassesThroughTheValuesAndMirrors) {
  const PolarSeries s = known(12, 2.0, 0.2, 2.5);
  Plot plot(polar_plot_svg({s}));
  const auto data = plot.with("data", 0);
  ASSERT_EQ(data.size(), 1u);
  const auto points = path_points(data[0]->Attribute("d"));
  ASSERT_EQ(points.size(), 24u);  // each bin and its mirror
  const double tol = 0.01 / plot.scale * 1.5;
  for (std::size_t j = 0; j < points.size(); ++j) {
    const auto [theta, r] = plot.polar(points[j]);
    EXPECT_NEAR(theta, (double(j % 12) + 0.5) * kPi / 12 + (j >= 12 ? kPi : 0.0), 1e-3);
    EXPECT_NEAR(r, s.values[j % 12], tol);
  }
  EXPECT_EQ(plot.with("marker", 0).size(), 24u);

  PolarPlotOptions half;
  half.mirror = false;
  Plot upper(polar_plot_svg({s}, half));
  EXPECT_EQ(path_points(upper.with("data", 0)[0]->Attribute("d")).size(), 12u);
  EXPECT_EQ(upper.with("marker", 0).size(), 12u);
  for (const Element* f : upper.with("fit", 0))
    for (const Point& p : path_points(f->Attribute("d")))
      EXPECT_LE(p.y, upper.cy + 0.01);  // the upper half plane only
  // Half circles for the grid, the same radial scale as the full plot.
  for (const Element* g : upper.with("grid"))
    EXPECT_STREQ(g->Name(), "path");
  EXPECT_NEAR(upper.scale, plot.scale, 1e-3);
}

TEST(PolarPlot, NegativeValuesAreDrawnAtTheirMagnitudeAndMarked) {
  const PolarSeries s = known(18, 1.0, 0.4, 0.3, true);  // -0.4 sin 2(theta - 0.3)
  PolarSeries positive = known(18, 0.5, 0.1, 0.0);
  Plot plot(polar_plot_svg({positive, s}));
  std::size_t negative_pieces = 0, positive_pieces = 0;
  for (const Element* f : plot.with("fit", 1)) {
    const bool negative = has_class(f, "negative");
    (negative ? negative_pieces : positive_pieces)++;
    if (negative) {
      EXPECT_NE(f->Attribute("stroke-dasharray"), nullptr);
    }
    for (const Point& p : path_points(f->Attribute("d"))) {
      const auto [theta, r] = plot.polar(p);
      const double tol = rounding_tolerance(s, theta, r, plot.scale);
      EXPECT_NEAR(r, std::abs(fit(s, theta)), tol) << theta;
      // Next to the pole, where the sign changes, the rounding may move theta across it.
      if (std::abs(fit(s, theta)) > tol) {
        EXPECT_EQ(fit(s, theta) < 0, negative) << theta;
      }
    }
  }
  // Over the full turn sin 2(theta - 0.3) changes sign four times.
  EXPECT_EQ(negative_pieces, 2u);
  EXPECT_GE(positive_pieces, 2u);
  std::size_t hollow = 0, negatives = 0;
  for (double v : s.values)
    negatives += v < 0;
  for (const Element* m : plot.with("marker", 1))
    if (has_class(m, "negative")) {
      ++hollow;
      EXPECT_STREQ(m->Attribute("fill"), "#ffffff");
    }
  EXPECT_EQ(hollow, 2 * negatives);
  EXPECT_TRUE(plot.with("negative", 0).empty());
  EXPECT_EQ(plot.with("legend-label").size(), 2u);
  EXPECT_EQ(plot.with("legend-note").size(), 1u);  // says what hollow and dashed mean
  EXPECT_TRUE(Plot(polar_plot_svg({positive})).with("legend-note").empty());
}

TEST(PolarPlot, TitleAndLabelsAreEscaped) {
  PolarSeries s = known(6, 1.0, 0.1, 0.0);
  s.label = "<f'_n> & \"co\"";
  PolarPlotOptions o;
  o.title = "case <A> & 'B' \u03b8";
  Plot plot(polar_plot_svg({s}, o));
  ASSERT_EQ(plot.with("title").size(), 1u);
  EXPECT_EQ(std::string(plot.with("title")[0]->GetText()), o.title);
  const std::string label = plot.with("legend-label")[0]->GetText();
  EXPECT_EQ(label.rfind(s.label, 0), 0u) << label;
}

TEST(PolarPlot, RefusesBadInputByName) {
  const auto message = [](const std::vector<PolarSeries>& series, PolarPlotOptions o = {}) {
    try {
      polar_plot_svg(series, o);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({}).find("no series"), std::string::npos);
  PolarSeries empty;
  empty.label = "P_B";
  EXPECT_NE(message({empty}).find("'P_B') has no values"), std::string::npos) << message({empty});
  PolarSeries nan = known(8, 1.0, 0.2, 0.0);
  nan.label = "fn";
  nan.values[3] = std::nan("");
  const std::string m = message({known(8, 1, 0, 0), nan});
  EXPECT_NE(m.find("value 3 of series 1 ('fn') is nan"), std::string::npos) << m;
  PolarSeries bad_fit = known(8, 1.0, 0.2, 0.0);
  bad_fit.a = INFINITY;
  EXPECT_NE(message({bad_fit}).find("a of series 0"), std::string::npos) << message({bad_fit});
  PolarPlotOptions no_fit;
  no_fit.show_fit = false;
  EXPECT_EQ(message({bad_fit}, no_fit), "no error");  // the fit is not drawn
  PolarPlotOptions tiny;
  tiny.size_px = 10;
  EXPECT_NE(message({known(4, 1, 0, 0)}, tiny).find("size_px"), std::string::npos);
}

TEST(PolarPlot, AllZeroSeriesStillDraws) {
  PolarSeries s;
  s.label = "zero";
  s.values.assign(9, 0.0);
  Plot plot(polar_plot_svg({s}));
  EXPECT_GT(plot.scale, 0.0);
  EXPECT_EQ(plot.with("marker", 0).size(), 18u);
}

}  // namespace
}  // namespace granular
