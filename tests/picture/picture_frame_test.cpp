// Pictures of frames: the SVG parses, has one shape per grain (plus images at the seam), one
// bar per force-bearing contact pair, and its geometry maps back onto the frame.
#include <gtest/gtest.h>
#include <tinyxml2.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "analysis/frame.hpp"
#include "picture/frame_picture.hpp"

namespace granular {
namespace {

constexpr double kPi = 3.14159265358979323846;

// --- frames ---------------------------------------------------------------------------------

Frame box(double period, double height) {
  Frame f;
  f.period_origin = 0.0;
  f.period_length = period;
  f.bottom_level = 0.0;
  f.top_level = height;
  return f;
}

std::int32_t add_grain(Frame& f, Vec2 p, double d, double lambda = 1.0, double angle = 0.0,
                       std::int8_t glued = 0) {
  f.position.push_back(p);
  f.angle.push_back(angle);
  f.diameter.push_back(d);
  f.lambda.push_back(lambda);
  f.velocity.push_back(Vec2::Zero());
  f.angular_velocity.push_back(0.0);
  f.glued.push_back(glued);
  return static_cast<std::int32_t>(f.grains() - 1);
}

// A contact point between a and b (a wall code for b: the point below or above a).
void touch(Frame& f, std::int32_t a, std::int32_t b, double fn, std::uint8_t feature = 0) {
  FrameContact c;
  c.a = a;
  c.b = b;
  c.feature = feature;
  c.fn = fn;
  const Vec2 pa = f.position[a];
  if (b >= 0) {
    Vec2 d = f.position[b] - pa;
    if (f.period_length > 0) d.x() -= f.period_length * std::nearbyint(d.x() / f.period_length);
    c.branch = d;
    c.normal = d.normalized();
    c.point = pa + 0.5 * d;
  } else {
    const double y = b == kBottomWall ? f.bottom_level : f.top_level;
    c.point = Vec2(pa.x() + 0.1 * feature, y);
    c.normal = Vec2(0.0, b == kBottomWall ? -1.0 : 1.0);
    c.branch = c.point - pa;
  }
  f.contacts.push_back(c);
}

// --- reading the SVG back -------------------------------------------------------------------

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

struct Picture {
  tinyxml2::XMLDocument xml;
  std::vector<const Element*> all;

  explicit Picture(const std::string& doc) {
    const tinyxml2::XMLError error = xml.Parse(doc.c_str(), doc.size());
    EXPECT_EQ(error, tinyxml2::XML_SUCCESS) << xml.ErrorStr();
    if (error != tinyxml2::XML_SUCCESS) return;
    const Element* root = xml.RootElement();
    EXPECT_STREQ(root->Name(), "svg");
    EXPECT_STREQ(root->Attribute("xmlns"), "http://www.w3.org/2000/svg");
    EXPECT_NE(root->Attribute("viewBox"), nullptr);
    collect(root, all);
  }
  // Elements with class `cls`, with or without the class "image".
  std::vector<const Element*> with(const std::string& cls, bool image) const {
    std::vector<const Element*> out;
    for (const Element* e : all)
      if (has_class(e, cls) && has_class(e, "image") == image) out.push_back(e);
    return out;
  }
  double num(const Element* e, const char* name) const {
    const char* v = e->Attribute(name);
    EXPECT_NE(v, nullptr) << name;
    return v ? std::stod(v) : std::nan("");
  }
};

// The frame -> picture map as the wall lines and the period's edges show it.
struct Map {
  double left = 0, right = 0, bottom = 0, top = 0;  // px of x = origin, origin + L, y levels
  double scale = 0;
  Vec2 px(const Frame& f, Vec2 w) const {
    return {left + (w.x() - f.period_origin) * scale, bottom - (w.y() - f.bottom_level) * scale};
  }
};

Map map_of(const Picture& pic, const Frame& f) {
  Map m;
  const auto walls = pic.with("wall", false);
  const auto edges = pic.with("period-edge", false);
  EXPECT_EQ(walls.size(), 2u);
  EXPECT_EQ(edges.size(), 2u);
  if (walls.size() != 2 || edges.size() != 2) return m;
  m.bottom = pic.num(walls[0], "y1");
  m.top = pic.num(walls[1], "y1");
  m.left = pic.num(edges[0], "x1");
  m.right = pic.num(edges[1], "x1");
  m.scale = (m.right - m.left) / f.period_length;
  // y is flipped (the top wall is higher up, smaller y in the picture) and the aspect kept.
  EXPECT_LT(m.top, m.bottom);
  EXPECT_NEAR((m.bottom - m.top) / f.height(), m.scale, 1e-3);
  return m;
}

std::map<int, int> count_by_grain(const std::vector<const Element*>& elements) {
  std::map<int, int> n;
  for (const Element* e : elements)
    ++n[e->IntAttribute("data-grain", -1)];
  return n;
}

// Rotation of a grain's SVG transform "rotate(a X Y)": a, X, Y.
std::array<double, 3> rotation(const Element* e) {
  std::array<double, 3> r{std::nan(""), std::nan(""), std::nan("")};
  const char* t = e->Attribute("transform");
  EXPECT_NE(t, nullptr);
  if (t) {
    EXPECT_EQ(std::sscanf(t, "rotate(%lf %lf %lf)", &r[0], &r[1], &r[2]), 3) << t;
  }
  return r;
}

const double kTol = 0.06;  // px: the coordinates' rounding (at most 2 decimals here) and slack

// --- tests ----------------------------------------------------------------------------------

TEST(FramePicture, EmptyFramesParse) {
  Frame periodic = box(10.0, 5.0);
  Picture a(frame_svg(periodic));
  EXPECT_TRUE(a.with("grain", false).empty());
  EXPECT_TRUE(a.with("force", false).empty());
  map_of(a, periodic);

  Frame plain = box(0.0, 5.0);  // not periodic: no edges, no clip
  Picture b(frame_svg(plain));
  EXPECT_TRUE(b.with("period-edge", false).empty());
  EXPECT_EQ(b.with("wall", false).size(), 2u);
  EXPECT_EQ(b.xml.RootElement()->FirstChildElement("defs")->FirstChildElement("clipPath"), nullptr);
}

TEST(FramePicture, DiskMapsThroughTheFlippedAxis) {
  Frame f = box(10.0, 6.0);
  f.bottom_level = -1.0;
  add_grain(f, {2.0, 0.5}, 1.0);
  add_grain(f, {7.25, 3.75}, 1.5);
  FramePictureOptions o;
  o.width_px = 800;
  Picture pic(frame_svg(f, o));
  const Map m = map_of(pic, f);
  EXPECT_NEAR(m.scale, (800.0 - 20.0) / 10.0, 1e-9 + kTol / 10.0);  // the documented margins
  const auto grains = pic.with("grain", false);
  ASSERT_EQ(grains.size(), 2u);
  for (const Element* e : grains) {
    const int i = e->IntAttribute("data-grain", -1);
    ASSERT_TRUE(i == 0 || i == 1);
    EXPECT_STREQ(e->Name(), "circle");
    const Vec2 c = m.px(f, f.position[i]);
    EXPECT_NEAR(pic.num(e, "cx"), c.x(), kTol);
    EXPECT_NEAR(pic.num(e, "cy"), c.y(), kTol);
    EXPECT_NEAR(pic.num(e, "r"), 0.5 * f.diameter[i] * m.scale, kTol);
  }
  // The upper grain (1) is drawn higher up: a smaller picture y.
  std::map<int, double> cy;
  for (const Element* e : grains)
    cy[e->IntAttribute("data-grain")] = pic.num(e, "cy");
  EXPECT_LT(cy[1], cy[0]);
}

TEST(FramePicture, RoundedRectangleHasItsLengthWidthAndAngle) {
  Frame f = box(20.0, 10.0);
  const double angles[] = {0.0, 0.5, 2.0, -1.2, kPi / 2};
  for (int k = 0; k < 5; ++k)
    add_grain(f, {2.0 + 4.0 * k, 5.0}, 0.8, 1.0 + 2.0 * k + 0.5, angles[k]);
  Picture pic(frame_svg(f));
  const Map m = map_of(pic, f);
  const auto grains = pic.with("grain", false);
  ASSERT_EQ(grains.size(), 5u);
  for (const Element* e : grains) {
    const int i = e->IntAttribute("data-grain", -1);
    SCOPED_TRACE("grain " + std::to_string(i));
    ASSERT_GE(i, 0);
    EXPECT_STREQ(e->Name(), "rect");
    const double d = f.diameter[i] * m.scale;
    const double width = pic.num(e, "width"), height = pic.num(e, "height");
    EXPECT_NEAR(width, f.lambda[i] * d, kTol);  // lambda d long
    EXPECT_NEAR(height, d, kTol);               // d wide
    EXPECT_NEAR(pic.num(e, "rx"), 0.5 * d, kTol);
    EXPECT_NEAR(pic.num(e, "ry"), 0.5 * d, kTol);
    const auto [a, X, Y] = rotation(e);
    const Vec2 c = m.px(f, f.position[i]);
    EXPECT_NEAR(X, c.x(), kTol);
    EXPECT_NEAR(Y, c.y(), kTol);
    EXPECT_NEAR(pic.num(e, "x") + 0.5 * width, c.x(), kTol);
    EXPECT_NEAR(pic.num(e, "y") + 0.5 * height, c.y(), kTol);
    // The angle: y is flipped, so a counter-clockwise frame angle is a negative SVG rotation
    // (modulo the half turn that maps a stadium onto itself).
    const double expected = -f.angle[i] * 180.0 / kPi;
    EXPECT_NEAR(std::remainder(a - expected, 180.0), 0.0, 0.01) << a << " vs " << expected;
    // And the stadium's tip, rotated as SVG rotates (clockwise on screen for a > 0), lands on
    // the frame's tip centre + (lambda d / 2) (cos, sin) of the angle, or the opposite one.
    const double ar = a * kPi / 180.0;
    const Vec2 local(0.5 * width, 0.0);
    const Vec2 tip(X + std::cos(ar) * local.x(), Y + std::sin(ar) * local.x());
    const Vec2 frame_tip =
        m.px(f, f.position[i] + 0.5 * f.lambda[i] * f.diameter[i] *
                                    Vec2(std::cos(f.angle[i]), std::sin(f.angle[i])));
    const Vec2 other_tip = 2.0 * c - frame_tip;
    EXPECT_LT(std::min((tip - frame_tip).norm(), (tip - other_tip).norm()), 0.1);
  }
}

TEST(FramePicture, GrainsAcrossTheSeamHaveOneImage) {
  Frame f = box(10.0, 8.0);
  add_grain(f, {0.3, 1.0}, 1.0);                // 0: crosses the left edge
  add_grain(f, {5.0, 1.0}, 1.0);                // 1: inside
  add_grain(f, {9.5, 3.0}, 1.0, 3.0, 0.0);      // 2: a lying RCR across the right edge
  add_grain(f, {9.7, 5.0}, 1.0, 3.0, kPi / 2);  // 3: standing, its cap crosses
  add_grain(f, {9.4, 7.0}, 1.0, 3.0, kPi / 2);  // 4: standing, clear of the edge
  add_grain(f, {-0.2, 2.5}, 0.6);               // 5: x outside the period: wrapped to 9.8
  Picture pic(frame_svg(f));
  const Map m = map_of(pic, f);
  const auto primary = count_by_grain(pic.with("grain", false));
  ASSERT_EQ(primary.size(), 6u);
  for (const auto& [i, n] : primary)
    EXPECT_EQ(n, 1) << "grain " << i;
  const auto images = count_by_grain(pic.with("grain", true));
  EXPECT_EQ(images, (std::map<int, int>{{0, 1}, {2, 1}, {3, 1}, {5, 1}}));
  for (const Element* e : pic.with("grain", true)) {
    const int i = e->IntAttribute("data-grain");
    if (i == 0) {
      EXPECT_NEAR(pic.num(e, "cx"), m.px(f, {10.3, 1.0}).x(), kTol);
    } else if (i == 5) {
      EXPECT_NEAR(pic.num(e, "cx"), m.px(f, {-0.2, 2.5}).x(), kTol);
    } else if (i == 2) {
      EXPECT_NEAR(rotation(e)[1], m.px(f, {-0.5, 3.0}).x(), kTol);
    }
  }
  for (const Element* e : pic.with("grain", false)) {
    if (e->IntAttribute("data-grain") == 5) {
      EXPECT_NEAR(pic.num(e, "cx"), m.px(f, {9.8, 2.5}).x(), kTol);
    }
  }
  // The sample is cut at the period's edges.
  const Element* sample = pic.with("sample", false).at(0);
  EXPECT_STREQ(sample->Attribute("clip-path"), "url(#granular-period)");
}

TEST(FramePicture, OneBarPerActivePairAndFloatingGrains) {
  Frame f = box(10.0, 6.0);
  const auto g0 = add_grain(f, {0.4, 0.5}, 1.0);
  const auto g1 = add_grain(f, {9.6, 0.5}, 1.0);  // touches 0 across the seam
  const auto g2 = add_grain(f, {9.6, 1.45}, 1.0, 2.0, 0.0);
  const auto g3 = add_grain(f, {5.0, 3.0}, 1.0, 2.0, 0.0);
  const auto g4 = add_grain(f, {5.0, 4.0}, 1.0, 2.0, 0.0);
  const auto g5 = add_grain(f, {3.0, 5.5}, 1.0, 1.0, 0.0, 1);  // glued to the top wall
  touch(f, g0, g1, 2.0);                                       // across the seam
  touch(f, g0, kBottomWall, 1.0);                              // a wall counts as a neighbour
  touch(f, g1, g2, 0.5);
  touch(f, g3, g4, 1.0, 0);  // a two-point pair: one bar, force 1 + 2
  touch(f, g3, g4, 2.0, 1);
  touch(f, g2, kBottomWall, 0.0);  // not active
  touch(f, g5, kTopWall, 0.25);
  touch(f, g5, g4, 0.2);  // at the threshold below: not active

  FramePictureOptions o;
  o.active_threshold = 0.2;
  o.max_bar_width = 0.3;
  Picture pic(frame_svg(f, o));
  const Map m = map_of(pic, f);
  const auto bars = pic.with("force", false);
  ASSERT_EQ(bars.size(), 5u);  // 0-1, 0-wall, 1-2, the pair 3-4, 5-wall
  std::map<int, const Element*> by_contact;
  for (const Element* b : bars)
    by_contact[b->IntAttribute("data-contact", -1)] = b;
  EXPECT_EQ(by_contact.size(), 5u);
  ASSERT_TRUE(by_contact.count(0) && by_contact.count(1) && by_contact.count(2) &&
              by_contact.count(3) && by_contact.count(6));
  // Width proportional to the pair's force, the largest (3, the two-point pair) at
  // max_bar_width.
  const double w_max = 0.3 * m.scale;
  EXPECT_NEAR(pic.num(by_contact[3], "stroke-width"), w_max, kTol);
  EXPECT_NEAR(pic.num(by_contact[0], "stroke-width"), 2.0 / 3.0 * w_max, kTol);
  EXPECT_NEAR(pic.num(by_contact[6], "stroke-width"), 0.25 / 3.0 * w_max, kTol);
  // The bar across the seam goes to the minimum image, and once more from the other side.
  const Element* seam = by_contact[0];
  EXPECT_NEAR(pic.num(seam, "x1"), m.px(f, {0.4, 0}).x(), kTol);
  EXPECT_NEAR(pic.num(seam, "x2"), m.px(f, {-0.4, 0}).x(), kTol);
  const auto images = pic.with("force", true);
  ASSERT_EQ(images.size(), 1u);
  EXPECT_EQ(images[0]->IntAttribute("data-contact"), 0);
  EXPECT_NEAR(pic.num(images[0], "x1"), m.px(f, {10.4, 0}).x(), kTol);
  EXPECT_NEAR(pic.num(images[0], "x2"), m.px(f, {9.6, 0}).x(), kTol);
  // A wall bar ends on the wall line.
  EXPECT_NEAR(pic.num(by_contact[1], "y2"), m.bottom, kTol);

  // Floating: fewer than two active neighbours. 0: grain 1 and the wall; 1: grains 0 and 2;
  // 2: only 1; 3 and 4: only each other (the pair counts once); 5: glued, drawn apart.
  std::map<int, std::string> group;
  for (const Element* g : pic.all)
    if (has_class(g, "grains"))
      for (const Element* e = g->FirstChildElement(); e; e = e->NextSiblingElement())
        if (!has_class(e, "image")) group[e->IntAttribute("data-grain")] = g->Attribute("class");
  EXPECT_EQ(group, (std::map<int, std::string>{{0, "grains active"},
                                               {1, "grains active"},
                                               {2, "grains floating"},
                                               {3, "grains floating"},
                                               {4, "grains floating"},
                                               {5, "grains glued"}}));

  o.force_network = false;
  EXPECT_TRUE(Picture(frame_svg(f, o)).with("force", false).empty());
  o.force_network = true;
  o.active_threshold = 5.0;  // nothing is active
  EXPECT_TRUE(Picture(frame_svg(f, o)).with("force", false).empty());
}

// Grains on a lattice, lambda up to lambda_max, with contacts between neighbours. By default
// the cells leave room for the longest grain at any angle; a cell of about the mean diameter
// gives the density (pixels per grain) of a real packing, overlaps aside.
Frame lattice(int columns, int rows, double lambda_max, std::uint32_t seed, double cell = 0.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  if (cell == 0.0) cell = 1.0 + lambda_max;
  Frame f = box(columns * cell, rows * cell);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < columns; ++c) {
      const double lambda = u(rng) < 0.3 ? 1.0 : 1.0 + (lambda_max - 1.0) * u(rng);
      add_grain(f, {(c + 0.5) * cell + 0.2 * (u(rng) - 0.5), (r + 0.5) * cell}, 0.6 + 0.4 * u(rng),
                lambda, 2.0 * kPi * u(rng));
    }
  const auto at = [&](int r, int c) { return static_cast<std::int32_t>(r * columns + c); };
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < columns; ++c) {
      touch(f, at(r, c), at(r, (c + 1) % columns), u(rng) < 0.2 ? 0.0 : u(rng));
      if (r + 1 < rows) touch(f, at(r, c), at(r + 1, c), u(rng));
      if (r == 0) touch(f, at(r, c), kBottomWall, u(rng));
    }
  return f;
}

std::size_t active_pairs(const Frame& f) {
  std::set<std::pair<int, int>> pairs;
  for (const FrameContact& c : f.contacts)
    if (c.fn > 0.0) pairs.insert({std::min(c.a, c.b), std::max(c.a, c.b)});
  return pairs.size();
}

TEST(FramePicture, DisksAndLongGrainsEveryColouring) {
  for (double lambda_max : {1.0, 10.0}) {
    const Frame f = lattice(8, 5, lambda_max, 7);
    for (GrainColouring colouring :
         {GrainColouring::Activity, GrainColouring::Lambda, GrainColouring::None}) {
      SCOPED_TRACE("lambda_max " + std::to_string(lambda_max) + ", colouring " +
                   std::to_string(static_cast<int>(colouring)));
      FramePictureOptions o;
      o.colouring = colouring;
      Picture pic(frame_svg(f, o));
      const auto primary = count_by_grain(pic.with("grain", false));
      EXPECT_EQ(primary.size(), f.grains());
      for (const auto& [i, n] : primary)
        EXPECT_EQ(n, 1) << "grain " << i;
      EXPECT_EQ(pic.with("force", false).size(), active_pairs(f));
      for (const Element* e : pic.with("grain", false))
        EXPECT_STREQ(e->Name(), f.lambda[e->IntAttribute("data-grain")] == 1.0 ? "circle" : "rect");
      const bool legend = !pic.with("legend", false).empty();
      EXPECT_EQ(legend, colouring == GrainColouring::Lambda);
    }
  }
}

TEST(FramePicture, LambdaColoursRunFromTheScaleStartToItsEnd) {
  Frame f = box(10.0, 4.0);
  add_grain(f, {2.0, 2.0}, 1.0, 1.0);
  add_grain(f, {5.0, 2.0}, 1.0, 3.0);
  add_grain(f, {8.0, 2.0}, 1.0, 5.0, 0.0, -1);  // glued keeps its lambda colour
  FramePictureOptions o;
  o.colouring = GrainColouring::Lambda;
  Picture pic(frame_svg(f, o));
  std::map<int, std::string> fill;
  for (const Element* e : pic.with("grain", false))
    fill[e->IntAttribute("data-grain")] = e->Attribute("fill") ? e->Attribute("fill") : "";
  EXPECT_EQ(fill[0], "#440154");
  EXPECT_EQ(fill[1], "#21918c");
  EXPECT_EQ(fill[2], "#fde725");
  // The legend names the range.
  std::vector<std::string> labels;
  for (const Element* g : pic.with("legend", false))
    for (const Element* t = g->FirstChildElement("text"); t; t = t->NextSiblingElement("text"))
      labels.push_back(t->GetText());
  EXPECT_EQ(labels, (std::vector<std::string>{"\u03bb", "1", "3", "5"}));
}

TEST(FramePicture, TitleIsEscapedAndRoundTrips) {
  Frame f = box(10.0, 4.0);
  add_grain(f, {5.0, 2.0}, 1.0);
  FramePictureOptions o;
  o.title = "case <A> & \"S\" = '0.5', \u03bb \u2264 3";
  Picture pic(frame_svg(f, o));
  const auto titles = pic.with("title", false);
  ASSERT_EQ(titles.size(), 1u);
  EXPECT_EQ(std::string(titles[0]->GetText()), o.title);
  EXPECT_EQ(std::string(pic.xml.RootElement()->FirstChildElement("title")->GetText()), o.title);

  o.title = std::string("bad \x01 title");
  EXPECT_THROW(frame_svg(f, o), std::invalid_argument);
}

TEST(FramePicture, RefusesBadFramesAndOptions) {
  Frame f = box(10.0, 4.0);
  add_grain(f, {5.0, 2.0}, 1.0);
  const auto message = [&](const FramePictureOptions& o, const Frame& fr) {
    try {
      frame_svg(fr, o);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  FramePictureOptions o;
  o.width_px = 20;
  EXPECT_NE(message(o, f).find("width_px"), std::string::npos) << message(o, f);
  o = {};
  o.max_bar_width = -1;
  EXPECT_NE(message(o, f).find("max_bar_width"), std::string::npos) << message(o, f);
  o = {};
  o.active_threshold = std::nan("");
  EXPECT_NE(message(o, f).find("active_threshold"), std::string::npos) << message(o, f);
  Frame bad = f;
  bad.lambda[0] = 0.5;
  EXPECT_NE(message({}, bad).find("lambda"), std::string::npos) << message({}, bad);
}

TEST(FramePicture, TenThousandGrainsSizeAndTime) {
  // As dense as a sheared packing of grains of mean size about 1: 10 px per diameter.
  const Frame f = lattice(100, 100, 5.0, 11, 1.0);
  const auto start = std::chrono::steady_clock::now();
  const std::string doc = frame_svg(f);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  std::printf("10 000 grains, %zu contacts: %zu bytes (%.0f per grain), written in %.1f ms\n",
              f.contacts.size(), doc.size(), double(doc.size()) / 1e4, ms);
  Picture pic(doc);
  EXPECT_EQ(pic.with("grain", false).size(), f.grains());
  EXPECT_EQ(pic.with("force", false).size(), active_pairs(f));
  // Numbers are rounded: a few megabytes, not tens.
  EXPECT_LT(doc.size(), 4u << 20);
}

}  // namespace
}  // namespace granular
