#include "picture/frame_picture.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

#include "geometry/period.hpp"
#include "picture/svg_writer.hpp"

namespace granular {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kMarginPx = 10.0;
constexpr double kTitleBandPx = 30.0;
constexpr double kLegendBandPx = 50.0;
constexpr double kMinWidthPx = 100.0;     // below it margins and legend leave nothing to draw
constexpr double kDefaultBarWidth = 0.4;  // times the mean diameter

[[noreturn]] void bad(const std::string& what) {
  throw std::invalid_argument("frame_svg: " + what);
}

// A perceptually ordered scale (viridis at five stops, linear in between): elongation reads as
// lightness, also in grey print.
std::array<double, 3> lambda_colour(double t) {
  static constexpr std::array<std::array<double, 3>, 5> stops = {{{0x44, 0x01, 0x54},
                                                                  {0x3b, 0x52, 0x8b},
                                                                  {0x21, 0x91, 0x8c},
                                                                  {0x5e, 0xc9, 0x62},
                                                                  {0xfd, 0xe7, 0x25}}};
  t = std::clamp(t, 0.0, 1.0) * (stops.size() - 1);
  const std::size_t k = std::min<std::size_t>(static_cast<std::size_t>(t), stops.size() - 2);
  const double u = t - static_cast<double>(k);
  std::array<double, 3> c{};
  for (int j = 0; j < 3; ++j)
    c[j] = (1.0 - u) * stops[k][j] + u * stops[k + 1][j];
  return c;
}

std::string hex_colour(const std::array<double, 3>& c) {
  static const char* digits = "0123456789abcdef";
  std::string s = "#";
  for (double v : c) {
    const int b = std::clamp(static_cast<int>(std::lround(v)), 0, 255);
    s += digits[b >> 4];
    s += digits[b & 15];
  }
  return s;
}

// World (frame) coordinates to picture pixels, y flipped.
struct Layout {
  double x0 = 0.0, x1 = 1.0;     // world x range drawn
  double y0 = 0.0, y1 = 1.0;     // world y range drawn
  double scale = 1.0;            // pixels per length unit
  double left = 0.0, top = 0.0;  // pixel position of (x0, y1)
  double width = 0.0, height = 0.0;
  double px_x(double x) const { return left + (x - x0) * scale; }
  double px_y(double y) const { return top + (y1 - y) * scale; }
};

// Half extents of grain i's bounding box along x and y.
Vec2 half_extent(const Frame& f, std::size_t i) {
  const double h = f.half_length(i), r = f.radius(i);
  return {std::abs(std::cos(f.angle[i])) * h + r, std::abs(std::sin(f.angle[i])) * h + r};
}

void check_options(const FramePictureOptions& o) {
  if (!(o.width_px >= kMinWidthPx) || !std::isfinite(o.width_px))
    bad("width_px " + std::to_string(o.width_px) + " is not a width of at least " +
        std::to_string(kMinWidthPx) + " px");
  if (!(o.max_bar_width >= 0.0) || !std::isfinite(o.max_bar_width))
    bad("max_bar_width " + std::to_string(o.max_bar_width) + " is not a width (0: default)");
  if (!(o.active_threshold >= 0.0) || !std::isfinite(o.active_threshold))
    bad("active_threshold " + std::to_string(o.active_threshold) + " is not a force of at least 0");
  if (o.colouring != GrainColouring::Activity && o.colouring != GrainColouring::Lambda &&
      o.colouring != GrainColouring::None)
    bad("colouring " + std::to_string(static_cast<int>(o.colouring)) + " is not a colouring");
}

// One force-bearing contact pair: the points of a two-point contact are one pair (one bar, the
// sum of their forces), as they are one neighbour of each grain.
struct Bar {
  std::size_t first = 0;  // its first contact in Frame::contacts
  std::int32_t a = 0, b = 0;
  double force = 0.0;        // sum of fn over its active points
  Vec2 from = Vec2::Zero();  // centre of a, wrapped into the period
  Vec2 to = Vec2::Zero();    // centre of b (minimum image), or the wall point
};

std::vector<Bar> active_pairs(const Frame& f, const Period& period, double threshold,
                              const std::vector<Vec2>& centre) {
  const auto key = [&](std::size_t k) {
    const FrameContact& c = f.contacts[k];
    if (c.b < 0) return std::pair<std::int32_t, std::int32_t>(c.a, c.b);
    return std::pair<std::int32_t, std::int32_t>(std::min(c.a, c.b), std::max(c.a, c.b));
  };
  std::vector<std::size_t> order(f.contacts.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  // Stable: the pair's first contact in the frame's order comes first.
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t i, std::size_t j) { return key(i) < key(j); });
  std::vector<Bar> bars;
  for (std::size_t g = 0; g < order.size();) {
    std::size_t e = g;
    while (e < order.size() && key(order[e]) == key(order[g]))
      ++e;
    const FrameContact& c0 = f.contacts[order[g]];
    Bar bar;
    bar.first = order[g];
    bar.a = c0.a;
    bar.b = c0.b;
    bar.from = centre[c0.a];
    Vec2 wall_point = Vec2::Zero();
    for (std::size_t k = g; k < e; ++k) {
      const FrameContact& c = f.contacts[order[k]];
      if (!(c.fn > threshold)) continue;
      bar.force += c.fn;
      if (c.b < 0) {
        Vec2 d = c.point - bar.from;
        d.x() = period.min_image(d.x());
        wall_point += c.fn * d;
      }
    }
    if (bar.force > 0.0) {
      if (bar.b >= 0) {
        Vec2 d = centre[bar.b] - bar.from;
        d.x() = period.min_image(d.x());
        bar.to = bar.from + d;
      } else {
        // The points' force-weighted mean: where the resultant of a flat contact acts.
        bar.to = bar.from + wall_point / bar.force;
      }
      bars.push_back(bar);
    }
    g = e;
  }
  return bars;
}

// The shifts m (in periods) at which [lo, hi] + m L meets the period, m != 0.
template <class Fn>
void for_each_image(const Period& period, double lo, double hi, Fn&& fn) {
  if (!period.active()) return;
  const double l = period.length;
  const int reach = static_cast<int>(std::ceil((hi - lo) / l)) + 1;
  for (int m = -reach; m <= reach; ++m) {
    if (m == 0) continue;
    const double s = m * l;
    if (lo + s < period.origin + l && hi + s > period.origin) fn(s);
  }
}

class Painter {
 public:
  Painter(const Frame& f, const Layout& layout, svg::Writer& w) : f_(f), l_(layout), w_(w) {}

  void grain(std::size_t i, const Vec2& c, bool image, const std::string& fill) {
    const double x = l_.px_x(c.x()), y = l_.px_y(c.y());
    const double d = f_.diameter[i] * l_.scale;
    const char* cls = image ? "grain image" : "grain";
    if (f_.lambda[i] == 1.0) {
      w_.open("circle").attr("class", cls).attr("data-grain", std::to_string(i));
      w_.attr("cx", x).attr("cy", y).attr("r", 0.5 * d);
    } else {
      const double length = f_.lambda[i] * d;
      // The picture's y axis points down: a counter-clockwise angle in the frame is a negative
      // SVG rotation. A stadium is symmetric under a half turn, so the angle is brought into
      // [-90, 90].
      const double degrees = std::remainder(-f_.angle[i] * 180.0 / kPi, 180.0);
      w_.open("rect").attr("class", cls).attr("data-grain", std::to_string(i));
      w_.attr("x", x - 0.5 * length).attr("y", y - 0.5 * d);
      w_.attr("width", length).attr("height", d).attr("rx", 0.5 * d).attr("ry", 0.5 * d);
      w_.attr("transform", "rotate(" + svg::format_number(degrees, 2) + " " + w_.number(x) + " " +
                               w_.number(y) + ")");
    }
    if (!fill.empty()) w_.attr("fill", fill);
    w_.close();
  }

  void bar(const Bar& b, const Vec2& from, const Vec2& to, double width, bool image) {
    w_.open("line").attr("class", image ? "force image" : "force");
    w_.attr("data-contact", std::to_string(b.first));
    w_.attr("x1", l_.px_x(from.x())).attr("y1", l_.px_y(from.y()));
    w_.attr("x2", l_.px_x(to.x())).attr("y2", l_.px_y(to.y()));
    w_.attr("stroke-width", width).close();
  }

  void hline(const char* cls, double y) {
    w_.open("line").attr("class", cls).attr("x1", l_.px_x(l_.x0)).attr("y1", l_.px_y(y));
    w_.attr("x2", l_.px_x(l_.x1)).attr("y2", l_.px_y(y)).close();
  }

  void vline(const char* cls, double x, double y_lo, double y_hi) {
    w_.open("line").attr("class", cls).attr("x1", l_.px_x(x)).attr("y1", l_.px_y(y_lo));
    w_.attr("x2", l_.px_x(x)).attr("y2", l_.px_y(y_hi)).close();
  }

 private:
  const Frame& f_;
  const Layout& l_;
  svg::Writer& w_;
};

}  // namespace

std::string frame_svg(const Frame& frame, const FramePictureOptions& options) {
  frame.validate();
  check_options(options);
  const std::size_t n = frame.grains();
  const Period period{frame.period_origin, frame.period_length};

  std::vector<Vec2> centre(n);
  double d_min = 0.0, d_sum = 0.0, lambda_min = 0.0, lambda_max = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    centre[i] = Vec2(period.wrap(frame.position[i].x()), frame.position[i].y());
    d_min = i == 0 ? frame.diameter[i] : std::min(d_min, frame.diameter[i]);
    d_sum += frame.diameter[i];
    lambda_min = i == 0 ? frame.lambda[i] : std::min(lambda_min, frame.lambda[i]);
    lambda_max = i == 0 ? frame.lambda[i] : std::max(lambda_max, frame.lambda[i]);
  }
  const double d_mean = n > 0 ? d_sum / static_cast<double>(n) : 1.0;

  // The box drawn: the period (or the grains' extent) in x, the walls and grains in y.
  Layout l;
  l.y0 = frame.bottom_level;
  l.y1 = frame.top_level;
  double gx0 = 0.0, gx1 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 e = half_extent(frame, i);
    gx0 = i == 0 ? centre[i].x() - e.x() : std::min(gx0, centre[i].x() - e.x());
    gx1 = i == 0 ? centre[i].x() + e.x() : std::max(gx1, centre[i].x() + e.x());
    l.y0 = std::min(l.y0, centre[i].y() - e.y());
    l.y1 = std::max(l.y1, centre[i].y() + e.y());
  }
  if (period.active()) {
    l.x0 = period.origin;
    l.x1 = period.origin + period.length;
  } else if (n > 0) {
    l.x0 = gx0, l.x1 = gx1;
  } else {
    l.x0 = 0.0, l.x1 = l.y1 - l.y0;  // nothing to draw but the walls: a square
  }
  const bool legend = options.colouring == GrainColouring::Lambda && n > 0;
  const double title_band = options.title.empty() ? 0.0 : kTitleBandPx;
  l.scale = (options.width_px - 2.0 * kMarginPx) / (l.x1 - l.x0);
  l.left = kMarginPx;
  l.top = title_band + kMarginPx;
  l.width = options.width_px;
  l.height = l.top + (l.y1 - l.y0) * l.scale + kMarginPx + (legend ? kLegendBandPx : 0.0);

  // Enough decimals for 1/100 of the smallest grain, at most 3: small files, exact enough at
  // any zoom one looks at a grain with.
  const double step = n > 0 ? 0.01 * d_min * l.scale : 1.0;
  const int decimals = std::clamp(static_cast<int>(std::ceil(-std::log10(step))), 1, 3);
  svg::Writer w(l.width, l.height, decimals);

  const std::vector<Bar> bars = active_pairs(frame, period, options.active_threshold, centre);
  std::vector<int> active_neighbours(n, 0);
  double max_force = 0.0;
  for (const Bar& b : bars) {
    ++active_neighbours[b.a];
    if (b.b >= 0) ++active_neighbours[b.b];
    max_force = std::max(max_force, b.force);
  }

  if (!options.title.empty()) w.open("title").text(options.title).close();
  w.open("desc")
      .text("granular frame: step " + std::to_string(frame.step) + ", strain " +
            svg::format_number(frame.strain, 6) + ", " + std::to_string(n) + " grains, " +
            std::to_string(frame.contacts.size()) + " contacts")
      .close();

  w.open("defs");
  if (period.active()) {
    // Grains and bars that cross the seam are drawn on both sides and cut at the period's
    // edges, so the picture tiles as the sample does.
    w.open("clipPath").attr("id", "granular-period");
    w.open("rect").attr("x", l.px_x(l.x0)).attr("y", 0.0);
    w.attr("width", (l.x1 - l.x0) * l.scale).attr("height", l.height).close();
    w.close();
  }
  if (legend) {
    w.open("linearGradient").attr("id", "granular-lambda-scale");
    for (int k = 0; k <= 8; ++k) {
      w.open("stop").attr("offset", k / 8.0).attr("stop-color", hex_colour(lambda_colour(k / 8.0)));
      w.close();
    }
    w.close();
  }
  w.close();

  w.open("rect").attr("class", "background").attr("width", "100%").attr("height", "100%");
  w.attr("fill", "#ffffff").close();
  if (!options.title.empty()) {
    w.open("text").attr("class", "title").attr("x", kMarginPx).attr("y", 0.7 * kTitleBandPx);
    w.attr("font-family", "sans-serif").attr("font-size", 16.0).text(options.title).close();
  }

  Painter paint(frame, l, w);
  w.open("g").attr("class", "sample");
  if (period.active()) w.attr("clip-path", "url(#granular-period)");

  // Grains, by group: each group carries the style of its grains.
  enum class State { Floating, Active, Glued, All };
  const auto state_of = [&](std::size_t i) {
    if (frame.glued[i] != 0) return State::Glued;
    if (options.colouring != GrainColouring::Activity) return State::All;
    return active_neighbours[i] < 2 ? State::Floating : State::Active;
  };
  const double stroke = std::clamp(0.04 * d_mean * l.scale, 0.2, 1.5);
  struct Group {
    State state;
    const char* cls;
    const char* fill;
    const char* stroke;
  };
  std::vector<Group> groups;
  switch (options.colouring) {
    case GrainColouring::Activity:
      groups = {{State::Floating, "grains floating", "#303030", "#000000"},
                {State::Active, "grains active", "#d4d4d4", "#5a5a5a"},
                {State::Glued, "grains glued", "#c8b48c", "#5a4a2a"}};
      break;
    case GrainColouring::Lambda:
      groups = {{State::All, "grains all", nullptr, "#303030"},
                {State::Glued, "grains glued", nullptr, "#000000"}};
      break;
    case GrainColouring::None:
      groups = {{State::All, "grains all", "none", "#8c8c8c"},
                {State::Glued, "grains glued", "#eee4d0", "#8c8c8c"}};
      break;
  }
  const double lambda_span = lambda_max - lambda_min;
  for (const Group& g : groups) {
    w.open("g").attr("class", g.cls);
    if (g.fill) w.attr("fill", g.fill);
    w.attr("stroke", g.stroke);
    // Glued grains carry an outline twice as thick: they are part of a wall.
    w.attr("stroke-width", g.state == State::Glued ? 2.0 * stroke : stroke);
    for (std::size_t i = 0; i < n; ++i) {
      if (state_of(i) != g.state) continue;
      std::string fill;
      if (options.colouring == GrainColouring::Lambda)
        fill = hex_colour(
            lambda_colour(lambda_span > 0.0 ? (frame.lambda[i] - lambda_min) / lambda_span : 0.0));
      paint.grain(i, centre[i], false, fill);
      const double ex = half_extent(frame, i).x();
      for_each_image(period, centre[i].x() - ex, centre[i].x() + ex,
                     [&](double s) { paint.grain(i, centre[i] + Vec2(s, 0.0), true, fill); });
    }
    w.close();
  }

  if (options.force_network && !bars.empty()) {
    const double max_width =
        (options.max_bar_width > 0.0 ? options.max_bar_width : kDefaultBarWidth * d_mean) * l.scale;
    w.open("g").attr("class", "forces");
    w.attr("stroke", options.colouring == GrainColouring::None ? "#000000" : "#c62828");
    w.attr("stroke-linecap", "round");
    for (const Bar& b : bars) {
      const double width = b.force / max_force * max_width;
      paint.bar(b, b.from, b.to, width, false);
      for_each_image(
          period, std::min(b.from.x(), b.to.x()), std::max(b.from.x(), b.to.x()),
          [&](double s) { paint.bar(b, b.from + Vec2(s, 0.0), b.to + Vec2(s, 0.0), width, true); });
    }
    w.close();
  }
  w.close();  // sample

  if (options.draw_walls) {
    w.open("g").attr("class", "walls").attr("stroke", "#000000").attr("fill", "none");
    w.open("g").attr("stroke-width", 2.0);
    paint.hline("wall", frame.bottom_level);
    paint.hline("wall", frame.top_level);
    w.close();
    if (period.active()) {
      w.open("g").attr("stroke-width", 1.0).attr("stroke-dasharray", "6 4");
      paint.vline("period-edge", l.x0, frame.bottom_level, frame.top_level);
      paint.vline("period-edge", l.x1, frame.bottom_level, frame.top_level);
      w.close();
    }
    w.close();
  }

  if (legend) {
    const double y = l.height - kLegendBandPx + 12.0;
    const double bar_width = std::min(300.0, l.width - 2.0 * kMarginPx - 60.0);
    const double x = kMarginPx + 20.0;
    w.open("g").attr("class", "legend").attr("font-family", "sans-serif");
    w.attr("font-size", 12.0);
    w.open("text").attr("x", kMarginPx).attr("y", y + 11.0).text("\u03bb").close();
    w.open("rect").attr("x", x).attr("y", y).attr("width", bar_width).attr("height", 12.0);
    w.attr("fill",
           lambda_span > 0.0 ? "url(#granular-lambda-scale)" : hex_colour(lambda_colour(0.0)));
    w.attr("stroke", "#303030").attr("stroke-width", 0.5).close();
    const int ticks = lambda_span > 0.0 ? 3 : 1;
    for (int k = 0; k < ticks; ++k) {
      const double t = ticks == 1 ? 0.0 : k / double(ticks - 1);
      const char* anchor = ticks == 1 || k == 0 ? "start" : (k == ticks - 1 ? "end" : "middle");
      w.open("text").attr("x", x + t * bar_width).attr("y", y + 28.0).attr("text-anchor", anchor);
      w.text(svg::format_number(lambda_min + t * lambda_span, 2)).close();
    }
    w.close();
  }
  return w.finish();
}

}  // namespace granular
