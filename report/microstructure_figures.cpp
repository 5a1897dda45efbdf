#include "report/microstructure_figures.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <set>
#include <stdexcept>

#include "picture/polar_plot.hpp"
#include "report/trend_check.hpp"

namespace granular::report {

namespace {

constexpr double kDegree = 180.0 / std::numbers::pi;

const char* case_name(int c) {
  return c == 0 ? "A" : "B";
}
int case_index(const RunKey& r) {
  return r.shape_case == ShapeCase::A ? 0 : 1;
}
std::string span_label(double s) {
  return "S = " + fixed_text(s, 2);
}

void require_finite(const RunMicro& r, const char* what, double v) {
  if (!std::isfinite(v))
    throw std::invalid_argument("report: run " + r.run_id + " has a non-finite " + what);
}
void require_finite(const RunMicro& r, const char* what, const MeanStd& v) {
  require_finite(r, what, v.mean);
  require_finite(r, what, v.std);
}

MeanStd degrees(const MeanStd& radians) {
  return {radians.mean * kDegree, radians.std * kDegree};
}

// The runs of one case, by S (ascending).
using BySpan = std::map<double, std::vector<const RunMicro*>>;

// Figures of one value per run against S, one series per named field.
struct Field {
  const char* label;
  const char* key;
  MeanStd RunMicro::*value;
};

// A figure of points: its names and axes.
Figure xy_figure(const std::string& id, const std::string& title, const std::string& x_label,
                 const std::string& y_label, const std::string& x_column = "size_span",
                 const std::string& series_column = "quantity") {
  Figure fig;
  fig.id = id;
  fig.title = title;
  fig.x_label = x_label;
  fig.y_label = y_label;
  fig.x_column = x_column;
  fig.series_column = series_column;
  return fig;
}

Figure against_span(const std::string& id, const std::string& title, const std::string& y_label,
                    const BySpan& runs, const std::vector<Field>& fields, bool axial,
                    double centre) {
  Figure fig = xy_figure(id, title, "size span S", y_label);
  for (std::size_t k = 0; k < fields.size(); ++k) {
    fig.series.push_back({fields[k].label, fields[k].key});
    for (const auto& [s, list] : runs) {
      std::vector<MeanStd> values;
      for (const RunMicro* r : list)
        values.push_back(axial ? degrees(r->*fields[k].value) : r->*fields[k].value);
      fig.points.push_back(axial ? make_axial_point(int(k), s, values, centre)
                                 : make_point(int(k), s, values));
    }
  }
  fig.error_kind = error_kind_text(fig.points);
  return fig;
}

// Per shape class against lambda, one series per S. `field` picks the class's value.
Figure by_class(const std::string& id, const std::string& title, const std::string& y_label,
                const BySpan& runs, MeanStd ClassSteady::*field) {
  Figure fig = xy_figure(id, title, "elongation lambda (centre of the class)", y_label, "lambda",
                         "size_span");
  int series = 0;
  for (const auto& [s, list] : runs) {
    fig.series.push_back({span_label(s), fixed_text(s, 2)});
    // Classes by their lower bound (the same classes in every run of one width).
    std::map<long, std::pair<double, std::vector<MeanStd>>> classes;
    for (const RunMicro* r : list)
      for (const ClassSteady& c : r->classes) {
        const MeanStd v = c.*field;
        if (!std::isfinite(v.mean) || !std::isfinite(v.std)) continue;  // an empty class
        auto& slot = classes[std::lround(c.lambda_low * 1000.0)];
        slot.first = 0.5 * (c.lambda_low + c.lambda_high);
        slot.second.push_back(v);
      }
    for (const auto& [low, entry] : classes)
      fig.points.push_back(make_point(series, entry.first, entry.second));
    ++series;
  }
  fig.error_kind = error_kind_text(fig.points);
  return fig;
}

// The series of `fig` whose key is S's label, or -1.
int series_of_span(const Figure& fig, double s) {
  for (std::size_t i = 0; i < fig.series.size(); ++i)
    if (fig.series[i].key == fixed_text(s, 2)) return int(i);
  return -1;
}

// The point of `series` nearest x (its x), or NaN.
double nearest_x(const Figure& fig, int series, double x) {
  double best = std::nan(""), d = 1e300;
  for (const FigurePoint& p : fig.points)
    if (p.series == series && std::abs(p.x - x) < d) {
      d = std::abs(p.x - x);
      best = p.x;
    }
  return best;
}

void add_claim(Figure& fig, const Claim& c) {
  fig.trends.push_back(check(c, fig.points));
  if (c.kind == Claim::Value) fig.references.push_back({c.at, c.value, c.text, c.series});
}

// The paper's statements on the figures by shape class.
void class_claims(Figure& z, Figure& c0, int c, const BySpan& runs) {
  // At S = 0 every grain has the same size: no class is the small or the large one.
  if (runs.empty() || runs.rbegin()->first <= 1e-9) return;
  const double top = runs.rbegin()->first;
  const int top_series = series_of_span(z, top);
  if (c == 0) {
    add_claim(z,
              {.kind = Claim::Increases,
               .series = top_series,
               .text = "case A, S = " + fixed_text(top, 2) + ": Z_lambda increases with lambda"});
    const double x = nearest_x(z, top_series, 5.0);
    if (std::isfinite(x) && std::abs(x - 5.0) <= 0.5)
      add_claim(z, {.kind = Claim::Value,
                    .series = top_series,
                    .at = x,
                    .value = 13.0,
                    .text = "case A, S = " + fixed_text(top, 2) +
                            ": about 13 contacts per grain at lambda = 5 (the class at " +
                            fixed_text(x, 2) + ")"});
    add_claim(c0, {.kind = Claim::Decreases,
                   .series = series_of_span(c0, top),
                   .text = "case A, S = " + fixed_text(top, 2) +
                           ": the floating grains are the small round ones (c0_lambda decreases "
                           "with lambda)"});
    return;
  }
  for (const auto& [s, list] : runs) {
    if (s <= 0.6 + 1e-9) continue;
    const int k = series_of_span(z, s);
    add_claim(z, {.kind = Claim::MaximumNear,
                  .series = k,
                  .at = 2.5,
                  .text = "case B, S = " + fixed_text(s, 2) +
                          ": the most connected grains have lambda near 2.5 (within 0.75)",
                  .near = 0.75});
    const double x = nearest_x(z, k, 2.5);
    if (std::isfinite(x) && std::abs(x - 2.5) <= 0.5)
      add_claim(z, {.kind = Claim::Value,
                    .series = k,
                    .at = x,
                    .value = 5.0,
                    .text = "case B, S = " + fixed_text(s, 2) +
                            ": about 5 contacts per grain at lambda = 2.5 (the class at " +
                            fixed_text(x, 2) + ")"});
  }
  double low = -1.0;
  for (const auto& [s, list] : runs)
    if (s > 1e-9) {
      low = s;
      break;
    }
  if (low > 0.0 && low < top)
    add_claim(c0, {.kind = Claim::Increases,
                   .series = series_of_span(c0, low),
                   .text = "case B, S = " + fixed_text(low, 2) +
                           ": the floating grains are mostly the small elongated ones (c0_lambda "
                           "increases with lambda)"});
  add_claim(c0, {.kind = Claim::Decreases,
                 .series = series_of_span(c0, top),
                 .text = "case B, S = " + fixed_text(top, 2) +
                         ": the large round grains rattle (c0_lambda decreases with lambda)"});
}

// Up to four spans for a polar plot: those nearest 0, 0.3, 0.6 and 0.9.
std::vector<double> polar_spans(const BySpan& runs) {
  std::set<double> chosen;
  for (const double want : {0.0, 0.3, 0.6, 0.9}) {
    double best = 0.0, d = 1e300;
    for (const auto& [s, list] : runs)
      if (std::abs(s - want) < d) {
        d = std::abs(s - want);
        best = s;
      }
    if (d < 1e300) chosen.insert(best);
  }
  return {chosen.begin(), chosen.end()};
}

Figure polar(const std::string& id, const std::string& title, const BySpan& runs,
             PolarSteady RunMicro::*field, bool sine_form) {
  Figure fig;
  fig.id = id;
  fig.title = title;
  fig.error_kind =
      "Points: the distribution pooled over each run's steady window, averaged "
      "over the seeds; lines: the fits";
  fig.csv = "size_span,bin,theta_deg,value,fit_mean,fit_a,fit_theta_deg\n";
  std::vector<PolarSeries> series;
  for (const double s : polar_spans(runs)) {
    const std::vector<const RunMicro*>& list = runs.at(s);
    const std::size_t bins = (list.front()->*field).values.size();
    PolarSeries ps;
    ps.label = span_label(s);
    ps.sine_form = sine_form;
    ps.values.assign(bins, 0.0);
    std::vector<int> filled(bins, 0);
    std::vector<MeanStd> thetas;  // degrees, for the axial mean
    for (const RunMicro* r : list) {
      const PolarSteady& p = r->*field;
      if (p.values.size() != bins)
        throw std::invalid_argument(
            "report: run " + r->run_id + " has " + std::to_string(p.values.size()) + " bins in " +
            id + ", another run at S " + fixed_text(s, 2) + " has " + std::to_string(bins));
      const double n = double(list.size());
      for (std::size_t k = 0; k < bins; ++k)
        if (std::isfinite(p.values[k])) {
          ps.values[k] += p.values[k];
          ++filled[k];
        }
      ps.mean += p.mean / n;
      ps.a += p.a / n;
      thetas.push_back({p.theta * kDegree, 0.0});
    }
    // A bin without branches has no mean force or length (NaN): the mean of the runs that
    // have some, or 0 (drawn at the pole) when none has.
    for (std::size_t k = 0; k < bins; ++k)
      ps.values[k] = filled[k] > 0 ? ps.values[k] / filled[k] : 0.0;
    // The fits' directions averaged as axes, in [0, 180) degrees.
    ps.theta = make_axial_point(0, s, thetas, 90.0).mean / kDegree;
    for (std::size_t k = 0; k < bins; ++k)
      fig.csv += fixed_text(s, 2) + "," + std::to_string(k) + "," +
                 exact_text((double(k) + 0.5) * 180.0 / double(bins)) + "," +
                 exact_text(ps.values[k]) + "," + exact_text(ps.mean) + "," + exact_text(ps.a) +
                 "," + exact_text(ps.theta * kDegree) + "\n";
    series.push_back(std::move(ps));
  }
  PolarPlotOptions options;
  options.title = title;
  fig.svg = polar_plot_svg(series, options);
  return fig;
}

// Figure 18's claims: a prediction against the measured q/p, by the paired relative
// difference (prediction - measured) / measured over every run of the case: its mean and
// twice the standard error of that mean over the runs. "Fits": reproduced when the mean's
// magnitude plus its bar is below 5 %, contrary when the magnitude less its bar is above;
// "mismatches": the other way round; not resolved in between.
TrendCheck prediction_check(const std::vector<const RunMicro*>& runs, MeanStd RunMicro::*field,
                            bool fits, const std::string& text) {
  TrendCheck t;
  t.claim = text;
  const double n = double(runs.size());
  double mean = 0.0;
  for (const RunMicro* r : runs)
    mean += ((r->*field).mean - r->q_over_p.mean) / r->q_over_p.mean / n;
  double ss = 0.0;
  for (const RunMicro* r : runs) {
    const double d = ((r->*field).mean - r->q_over_p.mean) / r->q_over_p.mean - mean;
    ss += d * d;
  }
  const double bar = runs.size() >= 2 ? 2.0 * std::sqrt(ss / (n - 1.0) / n) : 0.0;
  const bool close = std::abs(mean) + bar<0.05, far = std::abs(mean) - bar> 0.05;
  t.verdict = close ? (fits ? Verdict::Reproduced : Verdict::Contrary)
              : far ? (fits ? Verdict::Contrary : Verdict::Reproduced)
                    : Verdict::NotResolved;
  t.detail = "relative difference " + fixed_text(100.0 * mean, 1) + " % +- " +
             fixed_text(100.0 * bar, 1) + " % over " + std::to_string(runs.size()) +
             " runs (the bound: 5 %)";
  return t;
}

}  // namespace

std::vector<Figure> microstructure_figures(const std::vector<RunMicro>& runs) {
  std::vector<const RunKey*> keys;
  for (const RunMicro& r : runs)
    keys.push_back(&r);
  BySpan by_case[2];
  for (const std::size_t i : distinct_runs(keys)) {
    const RunMicro& r = runs[i];
    for (const auto& [what, v] : {std::pair{"q/p", &r.q_over_p},
                                  {"q/p prediction (sum)", &r.q_over_p_sum},
                                  {"q/p prediction (root)", &r.q_over_p_root},
                                  {"a_B", &r.a_branch},
                                  {"a_fn", &r.a_radial},
                                  {"a_ft", &r.a_orthoradial},
                                  {"a_l", &r.a_length},
                                  {"theta_B", &r.theta_branch},
                                  {"theta_fn", &r.theta_radial},
                                  {"theta_ft", &r.theta_orthoradial},
                                  {"theta_l", &r.theta_length},
                                  {"orientation", &r.orientation}})
      require_finite(r, what, *v);
    if (!(r.q_over_p.mean > 0.0))
      throw std::invalid_argument("report: run " + r.run_id + " has the q/p " +
                                  fixed_text(r.q_over_p.mean) +
                                  " (the predictions are relative "
                                  "to it)");
    for (const PolarSteady* p : {&r.branch, &r.radial_force, &r.orthoradial_force, &r.length}) {
      if (p->values.empty())
        throw std::invalid_argument("report: run " + r.run_id + " has an empty distribution");
      require_finite(r, "fit", p->mean);
      require_finite(r, "fit", p->a);
      require_finite(r, "fit", p->theta);
    }
    for (const RunMicro::OrientationAt& o : r.orientation_history) {
      require_finite(r, "strain", o.strain);
      require_finite(r, "orientation", o.angle);
    }
    by_case[case_index(r)][r.size_span].push_back(&r);
  }

  std::vector<Figure> figures;
  std::string section;
  const auto finish = [&](Figure fig) {
    if (fig.points.empty() && fig.svg.empty()) return;
    fig.section = section;
    if (fig.svg.empty()) draw_xy(fig);
    figures.push_back(std::move(fig));
  };

  // Figs. 9 and 10b-c: by shape class.
  section = "The shape classes";
  for (int c = 0; c < 2; ++c) {
    if (by_case[c].empty()) continue;
    const std::string n = case_name(c);
    Figure z = by_class("coordination_by_class_" + n,
                        "Coordination number by shape class Z_lambda, case " + n +
                            " (paper Fig. 9" + (c == 0 ? "a" : "b") + ")",
                        "Z_lambda", by_case[c], &ClassSteady::coordination);
    Figure c0 = by_class("floating_by_class_" + n,
                         "Proportion of floating grains by shape class c0_lambda, case " + n +
                             " (paper Fig. 10" + (c == 0 ? "b" : "c") + ")",
                         "c0_lambda", by_case[c], &ClassSteady::floating_fraction);
    class_claims(z, c0, c, by_case[c]);
    finish(std::move(z));
    finish(std::move(c0));
  }
  // Figs. 13-15: the angular distributions.
  section = "Angular distributions of branches and forces";
  for (int c = 0; c < 2; ++c) {
    if (by_case[c].empty()) continue;
    const std::string n = case_name(c);
    finish(polar("polar_branches_" + n,
                 "Branch orientations P_B(theta), case " + n + " (paper Fig. 13)", by_case[c],
                 &RunMicro::branch, false));
    finish(polar("polar_radial_force_" + n,
                 "Radial force <f'n>(theta), case " + n + " (paper Fig. 14)", by_case[c],
                 &RunMicro::radial_force, false));
    finish(polar("polar_orthoradial_force_" + n,
                 "Orthoradial force <f't>(theta), case " + n + " (paper Fig. 14)", by_case[c],
                 &RunMicro::orthoradial_force, true));
    finish(polar("polar_length_" + n, "Branch length <l>(theta), case " + n + " (paper Fig. 15)",
                 by_case[c], &RunMicro::length, false));
  }
  // Fig. 16: anisotropies.
  section = "Anisotropies and preferred directions";
  const std::vector<Field> anisotropies = {
      {"a_B (branches)", "a_B", &RunMicro::a_branch},
      {"a_fn (radial force)", "a_fn", &RunMicro::a_radial},
      {"a_ft (orthoradial force)", "a_ft", &RunMicro::a_orthoradial},
      {"a_l (branch length)", "a_l", &RunMicro::a_length}};
  for (int c = 0; c < 2; ++c) {
    if (by_case[c].empty()) continue;
    const std::string n = case_name(c);
    Figure fig =
        against_span("anisotropies_" + n, "Anisotropies against S, case " + n + " (paper Fig. 16)",
                     "anisotropy", by_case[c], anisotropies, false, 0.0);
    if (c == 0) {
      add_claim(fig,
                {.kind = Claim::Increases, .series = 0, .text = "case A: a_B increases with S"});
      add_claim(
          fig, {.kind = Claim::Constant, .series = 1, .text = "case A: a_fn is not affected by S"});
      add_claim(
          fig, {.kind = Claim::Constant, .series = 2, .text = "case A: a_ft is not affected by S"});
      add_claim(fig,
                {.kind = Claim::Increases, .series = 3, .text = "case A: a_l increases with S"});
    } else {
      add_claim(
          fig,
          {.kind = Claim::Constant, .series = 0, .text = "case B: a_B is roughly constant with S"});
      add_claim(fig, {.kind = Claim::Increases,
                      .series = 1,
                      .text = "case B: a_fn gradually increases with S"});
      add_claim(fig, {.kind = Claim::Constant,
                      .series = 2,
                      .text = "case B: a_ft is almost constant up to S = 0.7",
                      .x_to = 0.7});
      add_claim(fig,
                {.kind = Claim::Decreases, .series = 3, .text = "case B: a_l decreases with S"});
    }
    finish(std::move(fig));
  }
  // Fig. 17: preferred directions, in [45, 225) degrees (the paper's 135 and 180 both inside).
  const std::vector<Field> directions = {
      {"theta_B (branches)", "theta_B", &RunMicro::theta_branch},
      {"theta_fn (radial force)", "theta_fn", &RunMicro::theta_radial},
      {"theta_ft (orthoradial force)", "theta_ft", &RunMicro::theta_orthoradial},
      {"theta_l (branch length)", "theta_l", &RunMicro::theta_length}};
  for (int c = 0; c < 2; ++c) {
    if (by_case[c].empty()) continue;
    const std::string n = case_name(c);
    Figure fig = against_span("directions_" + n,
                              "Preferred directions against S, case " + n + " (paper Fig. 17)",
                              "direction (degrees)", by_case[c], directions, true, 135.0);
    if (c == 0) {
      add_claim(fig, {.kind = Claim::Value,
                      .series = 0,
                      .at = 0.0,
                      .value = 135.0,
                      .text = "case A: theta_B about 135 degrees at S = 0"});
      add_claim(fig, {.kind = Claim::Value,
                      .series = 0,
                      .at = 0.9,
                      .value = 180.0,
                      .text = "case A: theta_B about 180 degrees at S = 0.9"});
    } else {
      add_claim(fig, {.kind = Claim::Between,
                      .series = 0,
                      .value = 120.0,
                      .text = "case B: theta_B stays close to 135 degrees (within 15)",
                      .high = 150.0});
    }
    add_claim(fig, {.kind = Claim::Between,
                    .series = 1,
                    .value = 120.0,
                    .text = "case " + n +
                            ": the radial forces are largest near 135 degrees "
                            "(theta_fn within 15)",
                    .high = 150.0});
    add_claim(fig, {.kind = Claim::Constant,
                    .series = 2,
                    .text = "case " + n + ": theta_ft is independent of S (within 15 degrees)",
                    .tolerance = 15.0});
    finish(std::move(fig));
  }
  // Fig. 18: q/p and its two predictions.
  section = "The strength from the microstructure";
  {
    Figure fig = xy_figure("q_over_p_predictions",
                           "q/p measured and predicted from the anisotropies (paper Fig. 18)",
                           "size span S", "q/p");
    const std::vector<Field> fields = {
        {"measured", "measured", &RunMicro::q_over_p},
        {"sum (a_B + a_fn + a_ft + a_l) / 2", "sum", &RunMicro::q_over_p_sum},
        {"root sqrt(a_B^2 + a_fn^2 + a_ft^2 + a_l^2) / 2", "root", &RunMicro::q_over_p_root}};
    for (int c = 0; c < 2; ++c) {
      if (by_case[c].empty()) continue;
      const std::string n = case_name(c);
      Figure part = against_span("", "", "", by_case[c], fields, false, 0.0);
      const int first = static_cast<int>(fig.series.size());
      for (const FigureSeries& s : part.series)
        fig.series.push_back({"case " + n + " " + s.label, n + " " + s.key});
      for (FigurePoint p : part.points) {
        p.series += first;
        fig.points.push_back(p);
      }
      std::vector<const RunMicro*> all;
      for (const auto& [s, list] : by_case[c])
        all.insert(all.end(), list.begin(), list.end());
      fig.trends.push_back(
          prediction_check(all, &RunMicro::q_over_p_root, true,
                           "case " + n + ": the root of the squares fits q/p very well"));
      fig.trends.push_back(prediction_check(all, &RunMicro::q_over_p_sum, false,
                                            "case " + n + ": the sum mismatches q/p"));
    }
    fig.error_kind = error_kind_text(fig.points);
    finish(std::move(fig));
  }
  // Fig. 19: the shape classes' parts of q/p.
  for (int c = 0; c < 2; ++c) {
    if (by_case[c].empty()) continue;
    const std::string n = case_name(c);
    Figure fig = xy_figure(
        "class_strength_" + n,
        "Part of q/p carried by each shape class, q_i / p, case " + n + " (paper Fig. 19)",
        "size span S", "q_i / p", "size_span", "lambda_class");
    std::map<long, int> series_of;
    std::map<std::pair<int, double>, std::vector<MeanStd>> groups;
    for (const auto& [s, list] : by_case[c])
      for (const RunMicro* r : list)
        for (const ClassSteady& k : r->classes) {
          if (!std::isfinite(k.q_over_p.mean) || !std::isfinite(k.q_over_p.std)) continue;
          const long low = std::lround(k.lambda_low * 1000.0);
          if (!series_of.count(low)) {
            series_of[low] = static_cast<int>(fig.series.size());
            const std::string range =
                fixed_text(k.lambda_low, 1) + " to " + fixed_text(k.lambda_high, 1);
            fig.series.push_back({"lambda " + range, range});
          }
          groups[{series_of[low], s}].push_back(k.q_over_p);
        }
    for (const auto& [key, values] : groups)
      fig.points.push_back(make_point(key.first, key.second, values));
    fig.error_kind = error_kind_text(fig.points);
    finish(std::move(fig));
  }
  // The elongated grains' orientation, in [-90, 90) degrees from the horizontal.
  section = "The orientation of the elongated grains";
  {
    Figure fig =
        xy_figure("orientation", "Mean orientation of the elongated grains against S",
                  "size span S", "orientation (degrees from the horizontal)", "size_span", "case");
    fig.series = {{"case A", "A"}, {"case B", "B"}};
    for (int c = 0; c < 2; ++c)
      for (const auto& [s, list] : by_case[c]) {
        std::vector<MeanStd> values;
        for (const RunMicro* r : list)
          values.push_back(degrees(r->orientation));
        fig.points.push_back(make_axial_point(c, s, values, 0.0));
      }
    for (int c = 0; c < 2; ++c)
      if (!by_case[c].empty())
        add_claim(fig, {.kind = Claim::Between,
                        .series = c,
                        .value = 20.0,
                        .text = std::string("case ") + case_name(c) +
                                ": the elongated grains lie 20 to 30 degrees from the horizontal",
                        .high = 30.0});
    fig.error_kind = error_kind_text(fig.points);
    finish(std::move(fig));
  }
  // ... and against the strain, one series per S.
  for (int c = 0; c < 2; ++c) {
    if (by_case[c].empty()) continue;
    const std::string n = case_name(c);
    Figure fig = xy_figure(
        "orientation_strain_" + n,
        "Mean orientation of the elongated grains against the shear strain, case " + n,
        "shear strain", "orientation (degrees from the horizontal)", "strain", "size_span");
    int k = 0;
    for (const auto& [s, list] : by_case[c]) {
      fig.series.push_back({span_label(s), fixed_text(s, 2)});
      std::map<long, std::pair<double, std::vector<MeanStd>>> at;
      for (const RunMicro* r : list)
        for (const RunMicro::OrientationAt& o : r->orientation_history) {
          // Frames of one strain in every seed (checkpoints) differ by a few steps: 0.01 apart.
          const long key = std::lround(o.strain * 100.0);
          auto& slot = at[key];
          slot.first = static_cast<double>(key) / 100.0;
          slot.second.push_back({o.angle * kDegree, 0.0});
        }
      for (const auto& [key, entry] : at)
        fig.points.push_back(make_axial_point(k, entry.first, entry.second, 0.0));
      ++k;
    }
    fig.error_kind = "Bars: twice the standard error over the seeds (none with one seed)";
    finish(std::move(fig));
  }
  return figures;
}

}  // namespace granular::report
