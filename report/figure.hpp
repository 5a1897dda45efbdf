// A figure of the report (docs/campaign.md): points with error bars in named series, the
// paper's stated values, the verdicts of the paper's trends on it, and the picture and CSV the
// report writes. Also the two ways a point is made from the runs at one place: the mean over
// seeds with twice its standard error, or, with one seed, twice the run's own spread over its
// steady window.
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

enum class Verdict : unsigned char { Reproduced, Contrary, NotResolved, Agrees, Differs };
const char* to_string(Verdict v);

struct TrendCheck {
  std::string claim;  // the paper's statement, e.g. "case A: q/p decreases with S"
  Verdict verdict = Verdict::NotResolved;
  std::string detail;  // the numbers that decide it
};

// One point: the mean over the seeds at one place x of one series.
struct FigurePoint {
  int series = 0;
  double x = 0.0;
  int runs = 0;
  double mean = 0.0;
  double error = 0.0;  // the bar's half-length
};

struct FigureSeries {
  std::string label;  // the legend's, e.g. "case A"
  std::string key;    // the CSV's first column, e.g. "A"
};

struct Figure {
  std::string id;       // file name stem: "solid_fraction", "q_over_p", ...
  std::string title;    // with the paper's figure number
  std::string section;  // the report's heading above it (a new one where it changes)
  std::string note;     // more of the caption, after the title (the picture shows the title only)
  std::string x_label, y_label;
  std::string x_column = "size_span";  // the CSV's name of x
  std::string series_column = "case";  // the CSV's name of the series
  std::string error_kind;              // what the bars are
  std::vector<FigureSeries> series;
  std::vector<FigurePoint> points;
  std::vector<XyReference> references;
  std::vector<TrendCheck> trends;
  std::string svg;  // the picture; "" for a figure that is only a table
  // A table the HTML shows under the picture (or alone): its header and rows of cells.
  std::vector<std::string> table_header;
  std::vector<std::vector<std::string>> table_rows;
  // The data as text: SERIES,X,runs,mean,error per point (draw_xy writes it). A figure drawn
  // otherwise (a polar plot, a picture of a sample) brings its own, or none ("").
  std::string csv;
};

// Which run a figure's values come from.
struct RunKey {
  ShapeCase shape_case = ShapeCase::A;  // the study's case (a case-B study's S = 0 run too)
  double size_span = 0.0;
  std::uint64_t seed = 1;
  std::string run_id;
};

// The positions of the runs a report takes: a run given twice (the same run id) once. Throws
// std::invalid_argument for no runs, a run of case CUSTOM or with a non-finite size span
// (naming the run), and for two different runs at one (case, S, seed), e.g. a reduced and a
// full study (naming both): the figures would mix them.
std::vector<std::size_t> distinct_runs(const std::vector<const RunKey*>& runs);

// The point of the values of the runs at one (series, x): their mean; the bar twice the
// standard error of the mean over the runs with two or more, else twice the one run's
// standard deviation over its window. Throws std::invalid_argument for no values.
FigurePoint make_point(int series, double x, const std::vector<MeanStd>& values);

// The same for axial directions in degrees (theta and theta + 180 the same): the mean on the
// doubled-angle circle, placed in [centre - 90, centre + 90), and the spread of the folded
// differences from it (a bar of 90 degrees at least when the axes cancel out and have no mean).
FigurePoint make_axial_point(int series, double x, const std::vector<MeanStd>& degrees,
                             double centre);

// What the bars of a figure are, from whether some points have one run and some several.
std::string error_kind_text(const std::vector<FigurePoint>& points);

// Fills fig.svg (picture/xy_plot.hpp: one series per fig.series, the references as diamonds)
// and fig.csv (header SERIES,X,runs,mean,error; the values with every digit).
void draw_xy(Figure& fig);

// Numbers as text: `decimals` after the point; every digit (so that text reads back the same
// double).
std::string fixed_text(double v, int decimals = 4);
std::string exact_text(double v);

}  // namespace granular::report
