// The verdict of one statement of the paper on a figure's points (docs/campaign.md, "The
// report").
//
// "Increases" / "decreases" along x: the slope of a straight line fitted to the series' means
// (weighted by the bars, its standard error scaled up when the means scatter more than the
// bars say; unweighted, from the scatter alone, when some bar is zero), reproduced when it has
// the paper's sign and is more than twice its standard error, contrary when it is that far the
// other way, not resolved otherwise.
// "Roughly constant": the same line. Over the points' range it changes by (|slope| -+ 2
// standard errors) times the range: reproduced when even the most is below the change allowed
// (`tolerance`, or 15 % of the mean when that is 0), contrary when even the least is above it,
// not resolved otherwise.
// "A minimum (maximum) near x0": a parabola fitted the same way, reproduced when it is convex
// (concave) by more than twice the standard error of its curvature and its vertex lies within
// `near` of x0; the right shape with the vertex elsewhere differs; the other shape is contrary.
// "About v at x": agrees when the mean lies within its bar of v (a bar of zero: within 0.005).
// "Between low and high": agrees when every point's bar reaches into [low, high], differs
// otherwise (naming the points outside).
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "report/figure.hpp"

namespace granular::report {

struct Claim {
  enum Kind { Increases, Decreases, Constant, MinimumNear, MaximumNear, Value, Between } kind;
  int series = 0;          // whose points
  double at = 0.0;         // MinimumNear / MaximumNear: x0; Value: x
  double value = 0.0;      // Value: v; Between: low
  std::string text;        // the statement, as the report prints it
  double high = 0.0;       // Between: high
  double near = 0.15;      // MinimumNear / MaximumNear: how close the vertex must be
  double tolerance = 0.0;  // Constant: the change allowed over the range; 0: 15 % of the mean
  // Only the points with x_from <= x <= x_to (e.g. "for S > 0.6").
  double x_from = -std::numeric_limits<double>::infinity();
  double x_to = std::numeric_limits<double>::infinity();
};

TrendCheck check(const Claim& claim, const std::vector<FigurePoint>& points);

}  // namespace granular::report
