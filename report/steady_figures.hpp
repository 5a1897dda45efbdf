// The report's figures of steady-state values against the size span S (docs/campaign.md):
// solid fraction, q/p, coordination number Z and the proportion of floating grains c0, one
// series per case, with error bars, the paper's stated values and, per trend the paper states,
// whether these runs reproduce it.
//
// Error bars. With two or more seeds at a (case, S), the bar is twice the standard error of
// the mean over the seeds. With one seed it is the standard deviation of the run's values over
// its steady window: that measures the fluctuation in time, not the scatter between samples,
// and the figure says so.
//
// Trend checks. "Increases" / "decreases" with S: the slope of a straight line fitted to the
// means (weighted by the bars, its standard error scaled up when the means scatter more than
// the bars say; unweighted, from the scatter alone, when some bar is zero), reproduced when it
// has the paper's sign and is more than twice its standard error, contrary when it is that far
// the other way, not resolved otherwise. "A
// minimum near S0": a parabola fitted the same way, reproduced when it is convex by more than
// twice the standard error of its curvature and its vertex lies within 0.15 of S0 (convex with
// the vertex elsewhere: differs; concave: contrary). A stated
// value: agrees when the measured mean lies within its bar of it (a bar of zero: within 0.005).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "picture/xy_plot.hpp"
#include "protocol/run_params.hpp"

namespace granular::report {

struct MeanStd {
  double mean = 0.0, std = 0.0;
};

// One run's steady state, as the service's results give it.
struct RunSteady {
  ShapeCase shape_case = ShapeCase::A;  // the study's case (a case-B study's S = 0 run too)
  double size_span = 0.0;
  std::uint64_t seed = 1;
  std::string run_id;
  MeanStd solid_fraction, q_over_p, coordination, floating_fraction;
};

enum class Verdict : unsigned char { Reproduced, Contrary, NotResolved, Agrees, Differs };
const char* to_string(Verdict v);

struct TrendCheck {
  std::string claim;  // the paper's statement, e.g. "case A: q/p decreases with S"
  Verdict verdict = Verdict::NotResolved;
  std::string detail;  // the numbers that decide it
};

// One point of a figure: the mean over the seeds at one (case, S).
struct FigurePoint {
  ShapeCase shape_case = ShapeCase::A;
  double size_span = 0.0;
  int runs = 0;
  double mean = 0.0;
  double error = 0.0;  // the bar's half-length
};

struct Figure {
  std::string id;     // file name stem: "solid_fraction", "q_over_p", ...
  std::string title;  // with the paper's figure number
  std::string y_label;
  std::string error_kind;  // what the bars are
  std::vector<FigurePoint> points;
  std::vector<XyReference> references;
  std::vector<TrendCheck> trends;
  std::string svg;  // the picture (picture/xy_plot.hpp)
  std::string csv;  // case,size_span,runs,mean,error
};

// The four figures, in the order above. A run given twice (the same run id) counts once.
// Throws std::invalid_argument for no runs, a non-finite value or a run of case CUSTOM (naming
// the run), and for two runs at one (case, S, seed) (naming both).
std::vector<Figure> steady_figures(const std::vector<RunSteady>& runs);

}  // namespace granular::report
