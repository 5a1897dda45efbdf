#include "picture/polar_plot.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "picture/svg_writer.hpp"

namespace granular {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kMinSizePx = 150.0;
constexpr double kTitleBandPx = 28.0;
constexpr double kLabelMarginPx = 34.0;  // between the outer circle and the picture's edge
constexpr double kLegendRowPx = 18.0;
// Fit samples per half turn: at 1 degree the chords stay within 0.02 % of the radius.
constexpr int kFitSamples = 180;

constexpr std::array<const char*, 8> kPalette = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd",
                                                 "#ff7f0e", "#8c564b", "#e377c2", "#17becf"};

[[noreturn]] void bad(const std::string& what) {
  throw std::invalid_argument("polar_plot_svg: " + what);
}

std::string name_of(const std::vector<PolarSeries>& series, std::size_t i) {
  return "series " + std::to_string(i) + " ('" + series[i].label + "')";
}

void check(const std::vector<PolarSeries>& series, const PolarPlotOptions& o) {
  if (!(o.size_px >= kMinSizePx) || !std::isfinite(o.size_px))
    bad("size_px " + std::to_string(o.size_px) + " is below " + std::to_string(kMinSizePx));
  if (series.empty()) bad("no series to plot");
  for (std::size_t i = 0; i < series.size(); ++i) {
    const PolarSeries& s = series[i];
    if (s.values.empty()) bad(name_of(series, i) + " has no values");
    for (std::size_t k = 0; k < s.values.size(); ++k)
      if (!std::isfinite(s.values[k]))
        bad("value " + std::to_string(k) + " of " + name_of(series, i) + " is " +
            std::to_string(s.values[k]));
    if (!o.show_fit) continue;
    const std::array<std::pair<const char*, double>, 3> fit = {
        {{"mean", s.mean}, {"a", s.a}, {"theta", s.theta}}};
    for (const auto& [what, v] : fit)
      if (!std::isfinite(v))
        bad(std::string(what) + " of " + name_of(series, i) + " is " + std::to_string(v));
  }
}

double fit_value(const PolarSeries& s, double theta) {
  const double u = 2.0 * (theta - s.theta);
  return s.sine_form ? -s.mean * s.a * std::sin(u) : s.mean * (1.0 + s.a * std::cos(u));
}

// A round grid step: about four circles up to r_max.
double grid_step(double r_max) {
  const double raw = r_max / 4.0;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  for (double f : {1.0, 2.0, 2.5, 5.0})
    if (f * mag >= raw * (1.0 - 1e-12)) return f * mag;
  return 10.0 * mag;
}

std::string degrees_label(double degrees) {
  return svg::format_number(degrees, 1) + "\u00b0";
}

}  // namespace

std::string polar_plot_svg(const std::vector<PolarSeries>& series,
                           const PolarPlotOptions& options) {
  check(series, options);
  const bool mirror = options.mirror;
  const double turn = mirror ? 2.0 * kPi : kPi;  // the angular range drawn

  // The fit, sampled: it also sets the radial range, as a fit may reach past the data.
  std::vector<std::vector<double>> fit(series.size());
  const int samples = mirror ? 2 * kFitSamples : kFitSamples;
  double r_max = 0.0;
  bool any_negative = false;
  for (std::size_t i = 0; i < series.size(); ++i) {
    for (double v : series[i].values) {
      r_max = std::max(r_max, std::abs(v));
      any_negative = any_negative || v < 0.0;
    }
    if (!options.show_fit) continue;
    fit[i].resize(samples + 1);
    for (int j = 0; j <= samples; ++j) {
      fit[i][j] = fit_value(series[i], turn * j / samples);
      r_max = std::max(r_max, std::abs(fit[i][j]));
      any_negative = any_negative || fit[i][j] < 0.0;
    }
  }
  if (!(r_max > 0.0)) r_max = 1.0;  // all zero: any scale shows the point at the pole
  const double step = grid_step(r_max);
  const int rings = std::max(1, static_cast<int>(std::ceil(r_max / step * (1.0 - 1e-12))));
  const double r_outer = rings * step;

  const double size = options.size_px;
  const double title_band = options.title.empty() ? 0.0 : kTitleBandPx;
  const double radius_px = 0.5 * size - kLabelMarginPx;
  const double cx = 0.5 * size;
  const double cy = title_band + kLabelMarginPx + radius_px;
  const double plot_bottom = mirror ? cy + radius_px + kLabelMarginPx : cy + 0.6 * kLabelMarginPx;
  const std::size_t legend_rows = series.size() + (any_negative ? 1 : 0);
  const double height = plot_bottom + kLegendRowPx * static_cast<double>(legend_rows) + 10.0;
  const double k = radius_px / r_outer;
  const auto px = [&](double r, double theta) {
    return std::pair<double, double>(cx + k * r * std::cos(theta), cy - k * r * std::sin(theta));
  };

  svg::Writer w(size, height, 2);
  if (!options.title.empty()) w.open("title").text(options.title).close();
  w.open("rect").attr("class", "background").attr("width", "100%").attr("height", "100%");
  w.attr("fill", "#ffffff").close();
  if (!options.title.empty()) {
    w.open("text").attr("class", "title").attr("x", 0.5 * size).attr("y", 0.7 * kTitleBandPx);
    w.attr("text-anchor", "middle").attr("font-family", "sans-serif").attr("font-size", 15.0);
    w.text(options.title).close();
  }

  // Grid: circles (half circles without the mirror) at round radii, spokes every 30 degrees.
  w.open("g").attr("class", "axes").attr("fill", "none").attr("stroke", "#c8c8c8");
  w.attr("stroke-width", 0.8);
  for (int ring = 1; ring <= rings; ++ring) {
    const double v = ring * step;
    const double r = k * v;
    if (mirror) {
      w.open("circle").attr("class", "grid").attr("data-value", svg::format_number(v, 9));
      w.attr("cx", cx).attr("cy", cy).attr("r", r).close();
    } else {
      const std::string d = "M " + w.number(cx - r) + " " + w.number(cy) + " A " + w.number(r) +
                            " " + w.number(r) + " 0 0 1 " + w.number(cx + r) + " " + w.number(cy);
      w.open("path").attr("class", "grid").attr("data-value", svg::format_number(v, 9));
      w.attr("d", d).close();
    }
  }
  const int spokes = mirror ? 12 : 7;
  for (int s = 0; s < spokes; ++s) {
    const auto [x, y] = px(r_outer, s * kPi / 6.0);
    w.open("line").attr("class", "spoke").attr("x1", cx).attr("y1", cy).attr("x2", x);
    w.attr("y2", y).close();
  }
  w.close();

  w.open("g").attr("class", "labels").attr("font-family", "sans-serif").attr("font-size", 11.0);
  w.attr("fill", "#505050").attr("text-anchor", "middle").attr("dominant-baseline", "middle");
  for (int s = 0; s < spokes; ++s) {
    const auto [x, y] = px(r_outer + 15.0 / k, s * kPi / 6.0);
    w.open("text").attr("x", x).attr("y", y).text(degrees_label(30.0 * s)).close();
  }
  for (int ring = 1; ring <= rings; ++ring) {
    // Along the bisector of the first two spokes, clear of the angle labels.
    const auto [x, y] = px(ring * step, kPi / 12.0);
    w.open("text").attr("class", "value").attr("x", x + 2.0).attr("y", y);
    w.attr("text-anchor", "start").attr("font-size", 9.0);
    w.text(svg::format_number(ring * step, 6)).close();
  }
  w.close();

  for (std::size_t i = 0; i < series.size(); ++i) {
    const PolarSeries& s = series[i];
    const char* colour = kPalette[i % kPalette.size()];
    const std::string index = std::to_string(i);
    const std::size_t bins = s.values.size();
    const double width = kPi / static_cast<double>(bins);
    w.open("g").attr("class", "series").attr("data-series", index).attr("stroke", colour);

    // The data: a closed loop over the full turn with the mirror, the half turn's polyline
    // without.
    svg::PathData data(2);
    const int halves = mirror ? 2 : 1;
    for (int h = 0; h < halves; ++h)
      for (std::size_t b = 0; b < bins; ++b) {
        const auto [x, y] =
            px(std::abs(s.values[b]), (static_cast<double>(b) + 0.5) * width + h * kPi);
        if (data.empty())
          data.move_to(x, y);
        else
          data.line_to(x, y);
      }
    if (mirror) data.close();
    w.open("path").attr("class", "data").attr("data-series", index).attr("d", data.str());
    w.attr("fill", mirror ? colour : "none").attr("fill-opacity", mirror ? 0.08 : 0.0);
    w.attr("stroke-width", 1.2).close();
    for (int h = 0; h < halves; ++h)
      for (std::size_t b = 0; b < bins; ++b) {
        const bool negative = s.values[b] < 0.0;
        const auto [x, y] =
            px(std::abs(s.values[b]), (static_cast<double>(b) + 0.5) * width + h * kPi);
        w.open("circle").attr("class", negative ? "marker negative" : "marker");
        w.attr("data-series", index);
        w.attr("cx", x).attr("cy", y).attr("r", 2.5).attr("fill", negative ? "#ffffff" : colour);
        w.close();
      }

    // The fit, in pieces of one sign: a piece below zero is drawn at |f|, dashed. Where f
    // changes sign the curve passes through the pole, so each piece ends there.
    if (options.show_fit) {
      const std::vector<double>& f = fit[i];
      std::size_t j = 0;
      while (j < f.size()) {
        const bool negative = f[j] < 0.0;
        svg::PathData d(2);
        if (j > 0) d.move_to(cx, cy);  // the previous piece ended at a sign change
        for (; j < f.size() && (f[j] < 0.0) == negative; ++j) {
          const auto [x, y] = px(std::abs(f[j]), turn * static_cast<double>(j) / samples);
          if (d.empty())
            d.move_to(x, y);
          else
            d.line_to(x, y);
        }
        if (j < f.size()) d.line_to(cx, cy);
        w.open("path").attr("class", negative ? "fit negative" : "fit");
        w.attr("data-series", index).attr("d", d.str()).attr("fill", "none");
        w.attr("stroke-width", 2.0);
        if (negative) w.attr("stroke-dasharray", "5 3");
        w.close();
      }
    }
    w.close();
  }

  // Legend: one row per series, with the fit's parameters.
  w.open("g").attr("class", "legend").attr("font-family", "sans-serif").attr("font-size", 12.0);
  for (std::size_t i = 0; i < series.size(); ++i) {
    const PolarSeries& s = series[i];
    const char* colour = kPalette[i % kPalette.size()];
    const double y = plot_bottom + kLegendRowPx * (static_cast<double>(i) + 0.5);
    w.open("line").attr("x1", 12.0).attr("y1", y).attr("x2", 36.0).attr("y2", y);
    w.attr("stroke", colour).attr("stroke-width", 2.0).close();
    w.open("circle").attr("cx", 24.0).attr("cy", y).attr("r", 2.5).attr("fill", colour).close();
    std::string text = s.label;
    if (options.show_fit)
      text += "   a = " + svg::format_number(s.a, 3) +
              ", \u03b8\u2080 = " + degrees_label(s.theta * 180.0 / kPi);
    w.open("text").attr("class", "legend-label").attr("x", 44.0).attr("y", y + 4.0).text(text);
    w.close();
  }
  if (any_negative) {
    const double y = plot_bottom + kLegendRowPx * (static_cast<double>(series.size()) + 0.5);
    w.open("text").attr("class", "legend-note").attr("x", 12.0).attr("y", y + 4.0);
    w.attr("font-size", 11.0).text("hollow markers, dashed fit: negative, drawn at |value|");
    w.close();
  }
  w.close();
  return w.finish();
}

}  // namespace granular
