// SVG polar plots of angular distributions (P_B, <f'_n>, <f'_t>, <l> against the branch angle
// theta) with their second-order Fourier fits, as the paper's polar plots. See docs/pictures.md.
//
// What a test or a user finds in the picture: the grid circles (class="grid", data-value the
// radius they stand for, centred on the pole), per series i a <path class="data"
// data-series="i"> through the bin values and one <circle class="marker"> per point, and the
// fit as <path class="fit" data-series="i"> pieces (class="fit negative" where it is below 0).
#pragma once

#include <string>
#include <vector>

namespace granular {

struct PolarSeries {
  std::string label;
  // One per bin, bins of equal width over [0, pi): bin k is centred at (k + 0.5) pi / n.
  std::vector<double> values;
  // The fit: mean * (1 + a cos 2(theta - theta0)), or with sine_form
  // -mean * a * sin 2(theta - theta0) (the tangential force), which may be negative.
  double mean = 0.0;
  double a = 0.0;
  double theta = 0.0;  // theta0, radians
  bool sine_form = false;
};

struct PolarPlotOptions {
  double size_px = 420.0;  // width of the picture (and of the plot square)
  std::string title;
  bool mirror = true;  // draw theta + pi too (the full turn, as the paper); else the half plane
  bool show_fit = true;
};

// The radius is |value|: a negative value (a tangential force, or a fit with a > 1) is drawn at
// its magnitude, its marker hollow and the fit's negative pieces dashed. Throws
// std::invalid_argument naming the series and the bad value (no series, a series without
// values, a non-finite value or fit parameter, a size below 150 px).
std::string polar_plot_svg(const std::vector<PolarSeries>& series,
                           const PolarPlotOptions& options = {});

}  // namespace granular
