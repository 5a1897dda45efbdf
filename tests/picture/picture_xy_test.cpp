// Plots against one variable (picture/xy_plot.hpp): the SVG parses, a marker per point at its
// value, a bar per non-zero error, a diamond per published value, tick labels inside the
// axes' range, labels escaped, a span of almost nothing still drawn, and bad input refused by
// name.
#include <gtest/gtest.h>
#include <tinyxml2.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "picture/xy_plot.hpp"

namespace granular {
namespace {

using Element = tinyxml2::XMLElement;

void collect(const Element* e, std::vector<const Element*>& out) {
  for (const Element* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
    out.push_back(c);
    collect(c, out);
  }
}

std::vector<const Element*> of_class(const tinyxml2::XMLDocument& doc, const std::string& cls) {
  std::vector<const Element*> all, out;
  collect(doc.RootElement(), all);
  for (const Element* e : all)
    if (e->Attribute("class") && cls == e->Attribute("class")) out.push_back(e);
  return out;
}

TEST(XyPlot, MarkersBarsAndReferencesAtTheirValues) {
  const std::vector<XySeries> series = {
      {"case A <elongated>", {{0.0, 0.42, 0.01}, {0.5, 0.40, 0.02}, {0.9, 0.35, 0.0}}},
      {"case B", {{0.0, 0.42, 0.01}, {0.9, 0.46, 0.015}}}};
  const std::vector<XyReference> refs = {{0.0, 0.424, "paper & text", 1}, {0.9, 0.46, "p", 1}};
  XyPlotOptions o;
  o.title = "q/p against S";
  o.x_label = "S";
  o.y_label = "q/p";
  const std::string svg = xy_plot_svg(series, refs, o);
  tinyxml2::XMLDocument doc;
  ASSERT_EQ(doc.Parse(svg.c_str(), svg.size()), tinyxml2::XML_SUCCESS) << svg.substr(0, 300);
  const auto markers = of_class(doc, "marker");
  ASSERT_EQ(markers.size(), 5u);
  for (std::size_t s = 0, k = 0; s < series.size(); ++s)
    for (const XyPoint& p : series[s].points) {
      const Element* m = markers[k++];
      EXPECT_EQ(m->IntAttribute("data-series"), static_cast<int>(s));
      EXPECT_NEAR(m->DoubleAttribute("data-x"), p.x, 1e-9);
      EXPECT_NEAR(m->DoubleAttribute("data-y"), p.y, 1e-9);
    }
  EXPECT_EQ(of_class(doc, "bar").size(), 4u);        // the zero error draws none
  EXPECT_EQ(of_class(doc, "reference").size(), 3u);  // two values and the legend's diamond
  EXPECT_EQ(of_class(doc, "data").size(), 2u);
  // Tick labels are numbers within the data's range, widened by the margin.
  const auto ticks = of_class(doc, "tick");
  ASSERT_GE(ticks.size(), 6u);
  for (const Element* t : ticks) {
    const double v = std::stod(t->GetText());
    EXPECT_GE(v, -0.1) << t->GetText();
    EXPECT_LE(v, 1.0) << t->GetText();
  }
  // The labels arrive escaped and read back as given.
  EXPECT_NE(svg.find("case A &lt;elongated&gt;"), std::string::npos);
  EXPECT_NE(svg.find("paper &amp; text"), std::string::npos);
}

TEST(XyPlot, ASpanOfAlmostNothingIsStillDrawn) {
  // Means one unit in the last place apart and no bars: the ticks still advance.
  const double a = 0.1, b = std::nextafter(0.1, 1.0);
  const std::string svg = xy_plot_svg({{"flat", {{0.0, a, 0.0}, {0.5, b, 0.0}}}}, {}, {});
  tinyxml2::XMLDocument doc;
  ASSERT_EQ(doc.Parse(svg.c_str(), svg.size()), tinyxml2::XML_SUCCESS);
  EXPECT_EQ(of_class(doc, "marker").size(), 2u);
  EXPECT_LE(of_class(doc, "tick").size(), 128u);
  // One point only, and a series without points, are drawn too.
  EXPECT_NO_THROW(xy_plot_svg({{"one", {{0.3, 5.0, 0.0}}}, {"none", {}}}, {}, {}));
}

TEST(XyPlot, BadInputIsRefusedByName) {
  auto refused = [](const std::vector<XySeries>& s, const std::vector<XyReference>& r,
                    const XyPlotOptions& o, const std::string& needle) {
    try {
      xy_plot_svg(s, r, o);
      ADD_FAILURE() << "accepted; expected a message with " << needle;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  refused({}, {}, {}, "no series");
  refused({{"nan series", {{0.0, std::nan(""), 0.0}}}}, {}, {}, "nan series");
  refused({{"neg", {{0.0, 1.0, -0.5}}}}, {}, {}, "-0.5");
  refused({{"ok", {{0.0, 1.0, 0.0}}}}, {{INFINITY, 1.0, "far away", 0}}, {}, "far away");
  XyPlotOptions tiny;
  tiny.width_px = 100;
  refused({{"ok", {{0.0, 1.0, 0.0}}}}, {}, tiny, "150");
}

}  // namespace
}  // namespace granular
