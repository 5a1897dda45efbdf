#include "picture/xy_plot.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "picture/svg_writer.hpp"

namespace granular {

namespace {

const char* const kColours[] = {"#1f5fa8", "#c0392b", "#2e8b57", "#8e44ad", "#d35400"};

const char* colour(int series) {
  const int n = static_cast<int>(sizeof kColours / sizeof kColours[0]);
  return kColours[((series % n) + n) % n];
}

void refuse(const std::string& what, double value) {
  throw std::invalid_argument("xy_plot_svg: " + what + " " + std::to_string(value) +
                              " must be finite");
}

// A "nice" tick step: 1, 2 or 5 times a power of ten, about `count` steps over the span.
double tick_step(double span, int count) {
  const double raw = span / count;
  const double decade = std::pow(10.0, std::floor(std::log10(raw)));
  for (const double f : {1.0, 2.0, 5.0})
    if (f * decade >= raw) return f * decade;
  return 10.0 * decade;
}

// Decimals enough to tell ticks `step` apart.
int tick_decimals(double step) {
  return std::clamp(static_cast<int>(std::ceil(-std::log10(step) - 1e-9)), 0, 6);
}

}  // namespace

std::string xy_plot_svg(const std::vector<XySeries>& series,
                        const std::vector<XyReference>& references, const XyPlotOptions& options) {
  if (series.empty()) throw std::invalid_argument("xy_plot_svg: no series");
  if (!(options.width_px >= 150.0) || !(options.height_px >= 120.0))
    throw std::invalid_argument("xy_plot_svg: size " + std::to_string(options.width_px) + " x " +
                                std::to_string(options.height_px) +
                                " px is below 150 x 120 (or not a number)");
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const XySeries& s : series)
    for (const XyPoint& p : s.points) {
      if (!std::isfinite(p.x)) refuse("series '" + s.label + "': x", p.x);
      if (!std::isfinite(p.y)) refuse("series '" + s.label + "': y", p.y);
      if (!(p.error >= 0.0) || !std::isfinite(p.error))
        throw std::invalid_argument("xy_plot_svg: series '" + s.label + "': error " +
                                    std::to_string(p.error) + " must be finite and >= 0");
      x0 = std::min(x0, p.x), x1 = std::max(x1, p.x);
      y0 = std::min(y0, p.y - p.error), y1 = std::max(y1, p.y + p.error);
    }
  for (const XyReference& r : references) {
    if (!std::isfinite(r.x)) refuse("reference '" + r.label + "': x", r.x);
    if (!std::isfinite(r.y)) refuse("reference '" + r.label + "': y", r.y);
    x0 = std::min(x0, r.x), x1 = std::max(x1, r.x);
    y0 = std::min(y0, r.y), y1 = std::max(y1, r.y);
  }
  if (!std::isfinite(x0)) x0 = 0.0, x1 = 1.0, y0 = 0.0, y1 = 1.0;  // series without points
  // Margins: 5 % of the span, or of the value when the span is zero.
  // At least a millionth of the values' size too, so that ticks always advance.
  auto widen = [](double& lo, double& hi) {
    const double size = std::max(std::abs(lo), std::abs(hi));
    double pad = std::max(0.05 * (hi - lo), 1e-6 * size);
    if (!(pad > 0.0)) pad = 0.05;
    lo -= pad, hi += pad;
  };
  widen(x0, x1);
  widen(y0, y1);

  const double W = options.width_px, H = options.height_px;
  const double left = 70, right = 150, top = 40, bottom = 50;
  const double pw = std::max(W - left - right, 40.0), ph = std::max(H - top - bottom, 40.0);
  auto X = [&](double x) { return left + pw * (x - x0) / (x1 - x0); };
  auto Y = [&](double y) { return top + ph * (1.0 - (y - y0) / (y1 - y0)); };

  svg::Writer w(W, H, 2);
  w.open("style")
      .text(
          "text{font-family:sans-serif;font-size:12px}.title{font-size:14px}"
          ".grid{stroke:#e3e3e3;stroke-width:1}.axis{stroke:#333;stroke-width:1.2;fill:none}"
          ".data{fill:none;stroke-width:1.6}.bar{stroke-width:1.2}"
          ".reference{fill:white;stroke-width:1.5}")
      .close();
  w.open("rect").attr("width", W).attr("height", H).attr("fill", "white").close();
  w.open("text").attr("class", "title").attr("x", left).attr("y", 24).text(options.title).close();

  const double xs = tick_step(x1 - x0, 6), ys = tick_step(y1 - y0, 6);
  const int xd = tick_decimals(xs), yd = tick_decimals(ys);
  // Ticks by index from the first one, at most a few dozen (a step cannot be lost in rounding).
  auto ticks = [](double lo, double hi, double step, auto&& draw) {
    const double first = std::ceil(lo / step);
    for (int i = 0; i < 64; ++i) {
      const double t = (first + i) * step;
      if (t > hi + 1e-9 * step) break;
      draw(std::abs(t) < 1e-12 * step ? 0.0 : t);
    }
  };
  ticks(x0, x1, xs, [&](double t) {
    const double px = X(t);
    w.open("path")
        .attr("class", "grid")
        .attr("d", svg::PathData(2).move_to(px, top).line_to(px, top + ph).str())
        .close();
    w.open("text")
        .attr("class", "tick")
        .attr("x", px)
        .attr("y", top + ph + 16)
        .attr("text-anchor", "middle")
        .text(svg::format_number(t, xd))
        .close();
  });
  ticks(y0, y1, ys, [&](double t) {
    const double py = Y(t);
    w.open("path")
        .attr("class", "grid")
        .attr("d", svg::PathData(2).move_to(left, py).line_to(left + pw, py).str())
        .close();
    w.open("text")
        .attr("class", "tick")
        .attr("x", left - 6)
        .attr("y", py + 4)
        .attr("text-anchor", "end")
        .text(svg::format_number(t, yd))
        .close();
  });
  w.open("path")
      .attr("class", "axis")
      .attr("d", svg::PathData(2)
                     .move_to(left, top)
                     .line_to(left, top + ph)
                     .line_to(left + pw, top + ph)
                     .str())
      .close();
  w.open("text")
      .attr("x", left + pw / 2)
      .attr("y", H - 12)
      .attr("text-anchor", "middle")
      .text(options.x_label)
      .close();
  w.open("text")
      .attr("x", 16)
      .attr("y", top + ph / 2)
      .attr("text-anchor", "middle")
      .attr("transform", "rotate(-90 16 " + svg::format_number(top + ph / 2, 2) + ")")
      .text(options.y_label)
      .close();

  for (std::size_t i = 0; i < series.size(); ++i) {
    const XySeries& s = series[i];
    const int k = static_cast<int>(i);
    svg::PathData line(2);
    for (const XyPoint& p : s.points)
      line.empty() ? line.move_to(X(p.x), Y(p.y)) : line.line_to(X(p.x), Y(p.y));
    if (!line.empty())
      w.open("path")
          .attr("class", "data")
          .attr("data-series", k)
          .attr("stroke", colour(k))
          .attr("d", line.str())
          .close();
    for (const XyPoint& p : s.points) {
      if (p.error > 0.0) {
        const double px = X(p.x), lo = Y(p.y - p.error), hi = Y(p.y + p.error);
        w.open("path")
            .attr("class", "bar")
            .attr("data-series", k)
            .attr("stroke", colour(k))
            .attr("d", svg::PathData(2)
                           .move_to(px, lo)
                           .line_to(px, hi)
                           .move_to(px - 4, lo)
                           .line_to(px + 4, lo)
                           .move_to(px - 4, hi)
                           .line_to(px + 4, hi)
                           .str())
            .close();
      }
      w.open("circle")
          .attr("class", "marker")
          .attr("data-series", k)
          .attr("data-x", svg::format_number(p.x, 6))
          .attr("data-y", svg::format_number(p.y, 6))
          .attr("cx", X(p.x))
          .attr("cy", Y(p.y))
          .attr("r", 3.5)
          .attr("fill", colour(k))
          .close();
    }
    // Legend.
    const double ly = top + 10 + 20.0 * static_cast<double>(i);
    w.open("circle")
        .attr("cx", left + pw + 20)
        .attr("cy", ly)
        .attr("r", 4)
        .attr("fill", colour(k))
        .close();
    w.open("text").attr("x", left + pw + 30).attr("y", ly + 4).text(s.label).close();
  }
  for (std::size_t j = 0; j < references.size(); ++j) {
    const XyReference& r = references[j];
    const double px = X(r.x), py = Y(r.y), d = 6;
    w.open("path")
        .attr("class", "reference")
        .attr("data-x", svg::format_number(r.x, 6))
        .attr("data-y", svg::format_number(r.y, 6))
        .attr("stroke", colour(r.series))
        .attr("d", svg::PathData(2)
                       .move_to(px, py - d)
                       .line_to(px + d, py)
                       .line_to(px, py + d)
                       .line_to(px - d, py)
                       .close()
                       .str());
    w.open("title").text(r.label).close();
    w.close();
  }
  if (!references.empty()) {
    const double ly = top + 10 + 20.0 * static_cast<double>(series.size());
    w.open("path")
        .attr("class", "reference")
        .attr("stroke", "#333")
        .attr("d", svg::PathData(2)
                       .move_to(left + pw + 20, ly - 5)
                       .line_to(left + pw + 25, ly)
                       .line_to(left + pw + 20, ly + 5)
                       .line_to(left + pw + 15, ly)
                       .close()
                       .str())
        .close();
    w.open("text").attr("x", left + pw + 30).attr("y", ly + 4).text("published").close();
  }
  return w.finish();
}

}  // namespace granular
