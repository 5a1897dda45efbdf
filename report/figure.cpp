#include "report/figure.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <set>
#include <stdexcept>
#include <tuple>

namespace granular::report {

const char* to_string(Verdict v) {
  switch (v) {
    case Verdict::Reproduced:
      return "reproduced";
    case Verdict::Contrary:
      return "contrary";
    case Verdict::NotResolved:
      return "not resolved";
    case Verdict::Agrees:
      return "agrees";
    case Verdict::Differs:
      return "differs";
  }
  return "?";
}

std::string fixed_text(double v, int decimals) {
  char text[48];
  std::snprintf(text, sizeof text, "%.*f", decimals, v);
  return text;
}

std::string exact_text(double v) {
  char text[48];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

std::vector<std::size_t> distinct_runs(const std::vector<const RunKey*>& runs) {
  if (runs.empty()) throw std::invalid_argument("report: no runs with a result");
  std::vector<std::size_t> out;
  std::set<std::string> ids;
  std::map<std::tuple<int, double, std::uint64_t>, const RunKey*> at;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const RunKey& r = *runs[i];
    if (!ids.insert(r.run_id).second) continue;
    if (r.shape_case == ShapeCase::Custom)
      throw std::invalid_argument("report: run " + r.run_id +
                                  " is of case CUSTOM; the figures compare cases A and B");
    if (!std::isfinite(r.size_span))
      throw std::invalid_argument("report: run " + r.run_id + " has the size span " +
                                  fixed_text(r.size_span));
    const auto key = std::make_tuple(static_cast<int>(r.shape_case), r.size_span, r.seed);
    const auto [it, inserted] = at.emplace(key, &r);
    if (!inserted)
      throw std::invalid_argument("report: runs " + it->second->run_id + " and " + r.run_id +
                                  " are both case " + to_string(r.shape_case) + ", S " +
                                  fixed_text(r.size_span, 3) + ", seed " + std::to_string(r.seed) +
                                  ": report studies that differ only in their cases and spans");
    out.push_back(i);
  }
  return out;
}

FigurePoint make_point(int series, double x, const std::vector<MeanStd>& values) {
  if (values.empty()) throw std::invalid_argument("report: a point of no runs");
  FigurePoint p;
  p.series = series;
  p.x = x;
  p.runs = static_cast<int>(values.size());
  for (const MeanStd& v : values)
    p.mean += v.mean / p.runs;
  if (p.runs >= 2) {
    double ss = 0.0;
    for (const MeanStd& v : values)
      ss += (v.mean - p.mean) * (v.mean - p.mean);
    p.error = 2.0 * std::sqrt(ss / (p.runs - 1) / p.runs);
  } else {
    p.error = 2.0 * values.front().std;
  }
  return p;
}

FigurePoint make_axial_point(int series, double x, const std::vector<MeanStd>& degrees,
                             double centre) {
  if (degrees.empty()) throw std::invalid_argument("report: a point of no runs");
  constexpr double rad = std::numbers::pi / 180.0;
  double c = 0.0, s = 0.0;
  for (const MeanStd& v : degrees) {
    c += std::cos(2.0 * v.mean * rad);
    s += std::sin(2.0 * v.mean * rad);
  }
  // Into [centre - 90, centre + 90): the place the figure draws it.
  const auto fold = [](double d) { return d - 180.0 * std::floor(d / 180.0 + 0.5); };
  const double mean = centre + fold(std::atan2(s, c) / (2.0 * rad) - centre);
  std::vector<MeanStd> unfolded;
  for (const MeanStd& v : degrees)
    unfolded.push_back({mean + fold(v.mean - mean), v.std});
  FigurePoint p = make_point(series, x, unfolded);
  p.mean = mean;  // the circular mean, not the mean of the unfolded values
  // Axes that cancel out (e.g. 0 and 90 degrees) have no mean direction: the widest bar.
  if (std::hypot(c, s) < 1e-9 * static_cast<double>(degrees.size()))
    p.error = std::max(p.error, 90.0);
  return p;
}

std::string error_kind_text(const std::vector<FigurePoint>& points) {
  bool single = false, several = false;
  for (const FigurePoint& p : points)
    (p.runs >= 2 ? several : single) = true;
  if (several && !single) return "Bars: twice the standard error of the mean over the seeds";
  if (single && !several)
    return "Bars: twice the standard deviation over the steady window of the one run (its "
           "fluctuation in time, not the scatter between samples)";
  return "Bars: twice the standard error over the seeds where there are several, else twice "
         "the one run's standard deviation over its steady window";
}

void draw_xy(Figure& fig) {
  std::vector<XySeries> series(fig.series.size());
  for (std::size_t i = 0; i < fig.series.size(); ++i)
    series[i].label = fig.series[i].label;
  fig.csv = fig.series_column + "," + fig.x_column + ",runs,mean,error\n";
  for (const FigurePoint& p : fig.points) {
    if (p.series < 0 || std::size_t(p.series) >= series.size())
      throw std::invalid_argument("report: figure " + fig.id + " has a point of series " +
                                  std::to_string(p.series) + " of " +
                                  std::to_string(series.size()));
    series[std::size_t(p.series)].points.push_back({p.x, p.mean, p.error});
    fig.csv += fig.series[std::size_t(p.series)].key + "," + fixed_text(p.x, 3) + "," +
               std::to_string(p.runs) + "," + exact_text(p.mean) + "," + exact_text(p.error) + "\n";
  }
  // A series without points would be a legend entry for nothing.
  std::vector<XySeries> drawn;
  std::vector<int> index(series.size(), -1);
  for (std::size_t i = 0; i < series.size(); ++i)
    if (!series[i].points.empty()) {
      index[i] = static_cast<int>(drawn.size());
      drawn.push_back(series[i]);
    }
  std::vector<XyReference> references;
  for (XyReference r : fig.references) {
    if (r.series >= 0 && std::size_t(r.series) < index.size() && index[std::size_t(r.series)] >= 0)
      r.series = index[std::size_t(r.series)];
    references.push_back(r);
  }
  XyPlotOptions options;
  options.title = fig.title;
  options.x_label = fig.x_label;
  options.y_label = fig.y_label;
  fig.svg = xy_plot_svg(drawn, references, options);
}

}  // namespace granular::report
