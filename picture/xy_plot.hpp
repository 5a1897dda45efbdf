// An SVG plot of values against one variable with error bars (e.g. the steady q/p against the
// size span S, one series per case), with published values drawn beside them. See
// docs/pictures.md.
//
// What a test or a user finds in the picture: per series i one <path class="data"
// data-series="i"> through its points, one <circle class="marker" data-series="i" data-x
// data-y> per point and one <path class="bar" data-series="i"> per error bar longer than zero;
// per reference value one <path class="reference" data-x data-y> (a diamond) with a
// <title>; the axes' tick labels as <text class="tick">.
#pragma once

#include <string>
#include <vector>

namespace granular {

struct XyPoint {
  double x = 0.0, y = 0.0;
  double error = 0.0;  // the bar goes from y - error to y + error; 0: no bar
};

struct XySeries {
  std::string label;
  std::vector<XyPoint> points;  // drawn in this order
};

// A value read from elsewhere (a paper's text), drawn as a hollow diamond with its label.
struct XyReference {
  double x = 0.0, y = 0.0;
  std::string label;
  int series = 0;  // whose colour it takes
};

struct XyPlotOptions {
  std::string title, x_label, y_label;
  double width_px = 560.0, height_px = 380.0;
};

// The axes span the points, their bars and the references, with a margin; at least 150 x 120
// px. Throws std::invalid_argument naming the series and the bad value (no series, a point or a
// reference not finite, a negative or non-finite error, a size too small).
std::string xy_plot_svg(const std::vector<XySeries>& series,
                        const std::vector<XyReference>& references, const XyPlotOptions& options);

}  // namespace granular
