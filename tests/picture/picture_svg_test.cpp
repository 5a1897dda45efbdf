// The small SVG writer under the pictures: numbers, escaping, nesting, and refusals.
#include <gtest/gtest.h>
#include <tinyxml2.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "picture/svg_writer.hpp"

namespace granular::svg {
namespace {

TEST(SvgWriter, NumbersAreShortAndRounded) {
  EXPECT_EQ(format_number(1.23456, 2), "1.23");
  EXPECT_EQ(format_number(1.235001, 2), "1.24");
  EXPECT_EQ(format_number(2.0, 3), "2");
  EXPECT_EQ(format_number(2.5, 3), "2.5");
  EXPECT_EQ(format_number(-0.0001, 2), "0");  // no "-0"
  EXPECT_EQ(format_number(-0.0, 2), "0");
  EXPECT_EQ(format_number(-12.5, 1), "-12.5");
  EXPECT_EQ(format_number(1e6, 2), "1000000");
  EXPECT_EQ(format_number(0.1 + 0.2, 6), "0.3");
  EXPECT_EQ(format_number(123.0, 0), "123");
  EXPECT_EQ(format_number(1e300, 1).size(), 301u);
  EXPECT_THROW(format_number(std::nan(""), 2), std::invalid_argument);
  EXPECT_THROW(format_number(std::numeric_limits<double>::infinity(), 2), std::invalid_argument);
  try {
    format_number(1.0, 12);
    ADD_FAILURE() << "12 decimals accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("12"), std::string::npos) << e.what();
  }
}

TEST(SvgWriter, EscapesTextAndAttributes) {
  EXPECT_EQ(escape_text("a<b & c>\"d'"), "a&lt;b &amp; c&gt;\"d'");
  EXPECT_EQ(escape_attribute("<&\"'>"), "&lt;&amp;&quot;&apos;&gt;");
  EXPECT_EQ(escape_attribute("a\nb\tc"), "a&#10;b&#9;c");
  EXPECT_EQ(escape_text("\u03bb = 2 \u00b0"), "\u03bb = 2 \u00b0");  // UTF-8 passes through
  try {
    escape_text(std::string("bell\x07"));
    ADD_FAILURE() << "a control character accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("0x07"), std::string::npos) << e.what();
  }
  EXPECT_THROW(escape_text("\xC3"), std::invalid_argument);               // truncated sequence
  EXPECT_THROW(escape_text("\xC0\xAF"), std::invalid_argument);           // overlong '/'
  EXPECT_THROW(escape_attribute("\xED\xA0\x80"), std::invalid_argument);  // a surrogate
}

TEST(SvgWriter, WritesNestedElementsThatParseBack) {
  Writer w(200.5, 100, 2);
  w.open("g").attr("class", "outer").attr("stroke-width", 0.123456);
  w.open("circle").attr("cx", 1.0 / 3.0).attr("cy", 2).attr("r", 3).close();
  w.open("text").attr("x", 1).text("x < y & \"q\"").close();
  w.close();
  w.open("path").attr("d", PathData(1).move_to(0, 0).line_to(1.26, -2).close().str()).close();
  const std::string doc = w.finish();

  tinyxml2::XMLDocument xml;
  ASSERT_EQ(xml.Parse(doc.c_str()), tinyxml2::XML_SUCCESS) << doc;
  const tinyxml2::XMLElement* svg = xml.RootElement();
  ASSERT_STREQ(svg->Name(), "svg");
  EXPECT_STREQ(svg->Attribute("xmlns"), "http://www.w3.org/2000/svg");
  EXPECT_STREQ(svg->Attribute("viewBox"), "0 0 200.5 100");
  const tinyxml2::XMLElement* g = svg->FirstChildElement("g");
  ASSERT_NE(g, nullptr);
  EXPECT_STREQ(g->Attribute("stroke-width"), "0.12");
  const tinyxml2::XMLElement* c = g->FirstChildElement("circle");
  ASSERT_NE(c, nullptr);
  EXPECT_STREQ(c->Attribute("cx"), "0.33");
  EXPECT_EQ(c->FirstChild(), nullptr);  // written as an empty element
  EXPECT_STREQ(g->FirstChildElement("text")->GetText(), "x < y & \"q\"");
  EXPECT_STREQ(svg->FirstChildElement("path")->Attribute("d"), "M0 0 L1.3 -2 Z");
}

TEST(SvgWriter, RefusesMisuse) {
  Writer w(10, 10);
  EXPECT_THROW(w.open("bad name"), std::invalid_argument);
  EXPECT_THROW(w.open("1x"), std::invalid_argument);
  w.open("text").text("t");
  EXPECT_THROW(w.attr("x", 1.0), std::invalid_argument);  // after the content
  w.close();
  EXPECT_THROW(w.attr("x", 1.0), std::invalid_argument);  // no start tag open
  w.close();                                              // the root
  EXPECT_THROW(w.close(), std::invalid_argument);
  EXPECT_THROW(w.open("g"), std::invalid_argument);  // a second root
  EXPECT_THROW(Writer(0, 10), std::invalid_argument);
  EXPECT_THROW(Writer(10, std::nan("")), std::invalid_argument);
  EXPECT_THROW(PathData(2).line_to(1, 1), std::invalid_argument);
}

}  // namespace
}  // namespace granular::svg
