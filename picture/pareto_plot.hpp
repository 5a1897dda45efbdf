// The Pareto plot of the time-versus-error harness: run time against error, one mark per
// solver setting, the front (the settings no other one beats on both) highlighted.
#pragma once

#include <string>
#include <vector>

namespace granular::bench {

struct ParetoPoint {
  std::string label;  // e.g. "dt 2e-3 tol 1e-3 cap 10000"
  int series = 0;     // which family (case A, case B): colour and shape of the mark
  double time = 0.0;  // seconds, > 0
  double error = 0.0;
  double error_bar = 0.0;  // the error's statistical uncertainty (drawn as a bar)
  bool on_front = false;
};

// Sets on_front within each series: a point is on the front when no point of its series is
// at least as fast and at least as accurate and strictly better in one of the two.
void mark_front(std::vector<ParetoPoint>& points);

struct ParetoPlotText {
  std::string title, x_label, y_label;
  std::vector<std::string> series_names;  // legend, by series index
  // Horizontal lines (e.g. the reference's noise floor per series); NaN or <= 0: none.
  std::vector<double> floors;
};

// An SVG document with log-scaled axes. Errors of 0 are drawn at the bottom of the axis.
// Throws std::invalid_argument for an empty set or a non-positive time.
std::string pareto_svg(const std::vector<ParetoPoint>& points, const ParetoPlotText& text);

}  // namespace granular::bench
