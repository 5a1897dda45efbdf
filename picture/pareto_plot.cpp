#include "picture/pareto_plot.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "picture/svg_writer.hpp"

namespace granular::bench {

namespace {

const char* const kColours[] = {"#1f5fa8", "#c0392b", "#2e8b57", "#8e44ad"};

// Decades covering [lo, hi].
std::pair<double, double> decades(double lo, double hi) {
  return {std::pow(10.0, std::floor(std::log10(lo))), std::pow(10.0, std::ceil(std::log10(hi)))};
}

}  // namespace

void mark_front(std::vector<ParetoPoint>& points) {
  for (ParetoPoint& p : points) {
    p.on_front = true;
    for (const ParetoPoint& q : points) {
      if (&p == &q || q.series != p.series) continue;
      const bool no_worse = q.time <= p.time && q.error <= p.error;
      const bool better = q.time < p.time || q.error < p.error;
      if (no_worse && better) {
        p.on_front = false;
        break;
      }
    }
  }
}

std::string pareto_svg(const std::vector<ParetoPoint>& points, const ParetoPlotText& text) {
  if (points.empty()) throw std::invalid_argument("pareto_svg: no points");
  double tmin = std::numeric_limits<double>::infinity(), tmax = 0.0;
  double emin = std::numeric_limits<double>::infinity(), emax = 0.0;
  for (const ParetoPoint& p : points) {
    if (!(p.time > 0.0) || !std::isfinite(p.time))
      throw std::invalid_argument("pareto_svg: time " + std::to_string(p.time) + " of '" + p.label +
                                  "' must be a positive number");
    tmin = std::min(tmin, p.time);
    tmax = std::max(tmax, p.time);
    if (p.error > 0.0) emin = std::min(emin, p.error);
    emax = std::max(emax, p.error + p.error_bar);
  }
  for (double f : text.floors)
    if (f > 0.0) {
      emin = std::min(emin, f);
      emax = std::max(emax, f);
    }
  if (!std::isfinite(emin)) emin = emax > 0.0 ? emax / 10.0 : 1e-3;
  if (!(emax > emin)) emax = emin * 10.0;
  const auto [x0, x1] = decades(tmin, tmax);
  const auto [y0, y1] = decades(emin, emax);

  const double W = 760, H = 520, left = 90, right = 220, top = 50, bottom = 70;
  const double pw = W - left - right, ph = H - top - bottom;
  auto X = [&](double t) { return left + pw * std::log10(t / x0) / std::log10(x1 / x0); };
  auto Y = [&](double e) {
    const double v = std::max(e, y0);
    return top + ph * (1.0 - std::log10(v / y0) / std::log10(y1 / y0));
  };

  svg::Writer w(W, H, 2);
  w.open("style")
      .text(
          "text{font-family:sans-serif;font-size:12px}.title{font-size:15px}"
          ".grid{stroke:#ddd;stroke-width:1}.axis{stroke:#333;stroke-width:1.2;fill:none}"
          ".floor{stroke-dasharray:6 4;stroke-width:1.2}.front{fill:none;stroke-width:1.6}")
      .close();
  w.open("rect").attr("width", W).attr("height", H).attr("fill", "white").close();
  w.open("text").attr("class", "title").attr("x", left).attr("y", 28).text(text.title).close();
  // Grid lines at each decade (and 2, 5 between), labels at the decades.
  auto ticks = [](double lo, double hi, auto&& tick) {
    for (double d = lo; d <= hi * 1.0001; d *= 10.0)
      for (double m : {1.0, 2.0, 5.0}) {
        if (d * m > hi * 1.0001) break;
        tick(d * m, m == 1.0);
      }
  };
  ticks(x0, x1, [&](double t, bool decade) {
    w.open("line").attr("class", "grid").attr("x1", X(t)).attr("x2", X(t)).attr("y1", top);
    w.attr("y2", top + ph).close();
    if (!decade) return;
    w.open("text").attr("x", X(t)).attr("y", top + ph + 18).attr("text-anchor", "middle");
    w.text(svg::format_number(t, 6)).close();
  });
  ticks(y0, y1, [&](double e, bool decade) {
    w.open("line").attr("class", "grid").attr("x1", left).attr("x2", left + pw).attr("y1", Y(e));
    w.attr("y2", Y(e)).close();
    if (!decade) return;
    w.open("text").attr("x", left - 8).attr("y", Y(e) + 4).attr("text-anchor", "end");
    w.text(svg::format_number(e, 9)).close();
  });
  w.open("rect")
      .attr("class", "axis")
      .attr("x", left)
      .attr("y", top)
      .attr("width", pw)
      .attr("height", ph)
      .close();
  w.open("text")
      .attr("x", left + pw / 2)
      .attr("y", H - 22)
      .attr("text-anchor", "middle")
      .text(text.x_label)
      .close();
  w.open("text")
      .attr("transform", "translate(24 " + svg::format_number(top + ph / 2, 1) + ") rotate(-90)")
      .attr("text-anchor", "middle")
      .text(text.y_label)
      .close();

  int series_count = 0;
  for (const ParetoPoint& p : points)
    series_count = std::max(series_count, p.series + 1);
  for (int s = 0; s < series_count; ++s) {
    const char* colour = kColours[s % 4];
    if (std::size_t(s) < text.floors.size() && text.floors[std::size_t(s)] > 0.0) {
      const double f = text.floors[std::size_t(s)];
      w.open("line")
          .attr("class", "floor")
          .attr("stroke", colour)
          .attr("x1", left)
          .attr("x2", left + pw)
          .attr("y1", Y(f))
          .attr("y2", Y(f))
          .close();
    }
    // The front as a staircase through its points, fastest first.
    std::vector<const ParetoPoint*> front;
    for (const ParetoPoint& p : points)
      if (p.series == s && p.on_front) front.push_back(&p);
    std::sort(front.begin(), front.end(),
              [](const ParetoPoint* a, const ParetoPoint* b) { return a->time < b->time; });
    if (front.size() > 1) {
      svg::PathData d(2);
      d.move_to(X(front[0]->time), Y(front[0]->error));
      for (std::size_t i = 1; i < front.size(); ++i) {
        d.line_to(X(front[i]->time), Y(front[i - 1]->error));
        d.line_to(X(front[i]->time), Y(front[i]->error));
      }
      w.open("path").attr("class", "front").attr("stroke", colour).attr("d", d.str()).close();
    }
    for (const ParetoPoint& p : points) {
      if (p.series != s) continue;
      const double x = X(p.time), y = Y(p.error);
      if (p.error_bar > 0.0)
        w.open("line")
            .attr("stroke", colour)
            .attr("stroke-width", 1)
            .attr("x1", x)
            .attr("x2", x)
            .attr("y1", Y(std::max(p.error - p.error_bar, y0)))
            .attr("y2", Y(p.error + p.error_bar))
            .close();
      w.open("circle")
          .attr("cx", x)
          .attr("cy", y)
          .attr("r", p.on_front ? 5.5 : 4)
          .attr("fill", p.on_front ? colour : "white")
          .attr("stroke", colour)
          .attr("stroke-width", 1.5)
          .open("title")
          .text(p.label)
          .close()
          .close();
    }
    // Legend.
    const double ly = top + 10 + 22 * s;
    w.open("circle")
        .attr("cx", left + pw + 20)
        .attr("cy", ly)
        .attr("r", 5)
        .attr("fill", colour)
        .close();
    const std::string name =
        std::size_t(s) < text.series_names.size() ? text.series_names[std::size_t(s)] : "";
    w.open("text").attr("x", left + pw + 32).attr("y", ly + 4).text(name).close();
  }
  const double ly = top + 10 + 22 * series_count + 10;
  w.open("text").attr("x", left + pw + 14).attr("y", ly).text("filled: on the front").close();
  w.open("text")
      .attr("x", left + pw + 14)
      .attr("y", ly + 18)
      .text("dashed: 2 x reference's")
      .close();
  w.open("text").attr("x", left + pw + 14).attr("y", ly + 34).text("standard error").close();
  return w.finish();
}

}  // namespace granular::bench
