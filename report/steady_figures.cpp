#include "report/steady_figures.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <tuple>

namespace granular::report {

namespace {

std::string num(double v, int decimals = 4) {
  char text[48];
  std::snprintf(text, sizeof text, "%.*f", decimals, v);
  return text;
}

// Every digit, so the CSV reads back as the values the figure shows.
std::string exact(double v) {
  char text[48];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

// What the paper states about one descriptor.
struct Claim {
  enum Kind { Increases, Decreases, MinimumNear, Value } kind;
  ShapeCase shape_case;
  double at = 0.0;     // MinimumNear: S0; Value: S
  double value = 0.0;  // Value: the stated value
  std::string text;
};

struct Descriptor {
  const char* id;
  const char* title;
  const char* y_label;
  MeanStd RunSteady::*field;
  std::vector<Claim> claims;
};

std::vector<Descriptor> descriptors() {
  using K = Claim;
  return {
      {"solid_fraction",
       "Solid fraction at the steady state against S (paper Fig. 5)",
       "solid fraction",
       &RunSteady::solid_fraction,
       {{K::Increases, ShapeCase::A, 0, 0, "case A: the solid fraction increases with S"},
        {K::MinimumNear, ShapeCase::B, 0.4, 0,
         "case B: the solid fraction varies parabolically, lowest near S = 0.4"},
        {K::Value, ShapeCase::B, 0.4, 0.80, "case B: solid fraction about 0.80 at S = 0.4"}}},
      {"q_over_p",
       "Shear strength q/p at the steady state against S (paper Fig. 6)",
       "q/p",
       &RunSteady::q_over_p,
       {{K::Decreases, ShapeCase::A, 0, 0, "case A: q/p decreases with S"},
        {K::Increases, ShapeCase::B, 0, 0, "case B: q/p barely increases with S"},
        {K::Value, ShapeCase::B, 0.0, 0.424, "case B: q/p about 0.424 at S = 0"},
        {K::Value, ShapeCase::B, 0.9, 0.46, "case B: q/p about 0.46 at S = 0.9"}}},
      {"coordination",
       "Coordination number Z against S (paper Fig. 8)",
       "Z",
       &RunSteady::coordination,
       {{K::Decreases, ShapeCase::A, 0, 0, "case A: Z decreases with S"},
        {K::Increases, ShapeCase::B, 0, 0, "case B: Z slowly increases with S"}}},
      {"floating_fraction",
       "Proportion of floating grains c0 against S (paper Fig. 10a)",
       "c0",
       &RunSteady::floating_fraction,
       {{K::Increases, ShapeCase::A, 0, 0, "case A: c0 increases with S"},
        {K::MinimumNear, ShapeCase::B, 0.6, 0,
         "case B: c0 decreases with S to a minimum near S = 0.6"}}},
  };
}

// Least squares of a polynomial of `degree` (1 or 2) through the points: the coefficients and
// their standard errors. Weighted by the bars (taken as twice the standard deviation of each
// mean), with the covariance scaled up by the reduced chi-square when the points scatter more
// than their bars say; when some bar is zero (a steady window of one row), unweighted, with the
// scatter about the fit as the only measure of the error. Empty when there are too few points
// for the scatter to say anything.
struct Fit {
  Eigen::VectorXd c, se;
};
std::optional<Fit> fit(const std::vector<const FigurePoint*>& pts, int degree) {
  const int n = static_cast<int>(pts.size()), m = degree + 1;
  if (n < m + 1) return std::nullopt;
  const bool weighted =
      std::all_of(pts.begin(), pts.end(), [](const FigurePoint* p) { return p->error > 0.0; });
  Eigen::MatrixXd A(n, m);
  Eigen::VectorXd y(n), w(n);
  for (int i = 0; i < n; ++i) {
    double p = 1.0;
    for (int j = 0; j < m; ++j, p *= pts[i]->size_span)
      A(i, j) = p;
    y(i) = pts[i]->mean;
    const double sigma = pts[i]->error / 2.0;
    w(i) = weighted ? 1.0 / (sigma * sigma) : 1.0;
  }
  const Eigen::MatrixXd N = A.transpose() * w.asDiagonal() * A;
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(N);
  if (!lu.isInvertible()) return std::nullopt;
  Eigen::MatrixXd cov = lu.inverse();
  Fit f;
  f.c = cov * (A.transpose() * w.asDiagonal() * y);
  const Eigen::VectorXd r = y - A * f.c;
  const double chi2 = r.dot(w.asDiagonal() * r) / (n - m);
  cov *= weighted ? std::max(1.0, chi2) : chi2;
  f.se = cov.diagonal().cwiseSqrt();
  return f;
}

TrendCheck check(const Claim& claim, const std::vector<FigurePoint>& points) {
  TrendCheck t;
  t.claim = claim.text;
  std::vector<const FigurePoint*> own;
  for (const FigurePoint& p : points)
    if (p.shape_case == claim.shape_case) own.push_back(&p);
  switch (claim.kind) {
    case Claim::Increases:
    case Claim::Decreases: {
      const auto f = fit(own, 1);
      if (!f) {
        t.detail = "fewer than 3 size spans";
        return t;
      }
      const double b = f->c(1), se = f->se(1);
      const double sign = claim.kind == Claim::Increases ? 1.0 : -1.0;
      t.verdict = sign * b > 2.0 * se    ? Verdict::Reproduced
                  : -sign * b > 2.0 * se ? Verdict::Contrary
                                         : Verdict::NotResolved;
      t.detail = "slope " + num(b) + " per unit of S, standard error " + num(se);
      return t;
    }
    case Claim::MinimumNear: {
      const auto f = fit(own, 2);
      if (!f) {
        t.detail = "fewer than 4 size spans";
        return t;
      }
      const double c = f->c(2), se = f->se(2);
      if (c > 2.0 * se) {
        const double vertex = -f->c(1) / (2.0 * c);
        // A minimum, but elsewhere: the shape agrees, the place does not.
        t.verdict = std::abs(vertex - claim.at) <= 0.15 ? Verdict::Reproduced : Verdict::Differs;
        t.detail = "convex (curvature " + num(c) + ", standard error " + num(se) +
                   "), lowest at S = " + num(vertex, 2);
      } else if (c < -2.0 * se) {
        t.verdict = Verdict::Contrary;
        t.detail = "concave (curvature " + num(c) + ", standard error " + num(se) + ")";
      } else {
        t.detail = "curvature " + num(c) + " within twice its standard error " + num(se);
      }
      return t;
    }
    case Claim::Value: {
      const FigurePoint* at = nullptr;
      for (const FigurePoint* p : own)
        if (std::abs(p->size_span - claim.at) < 1e-9) at = p;
      if (!at) {
        t.detail = "no run at S = " + num(claim.at, 2);
        return t;
      }
      const double d = at->mean - claim.value;
      const double bound = at->error > 0.0 ? at->error : 0.005;
      t.verdict = std::abs(d) <= bound ? Verdict::Agrees : Verdict::Differs;
      t.detail = "measured " + num(at->mean) + " +- " + num(at->error) + " against " +
                 num(claim.value, 3) + " (difference " + num(d) + ")";
      return t;
    }
  }
  return t;
}

}  // namespace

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

std::vector<Figure> steady_figures(const std::vector<RunSteady>& runs) {
  if (runs.empty()) throw std::invalid_argument("report: no runs with a result");
  // One run per run id. Two runs at one (case, S, seed) are two different runs (another study's
  // friction, inertial number, grain count...): the figures would mix them, so they are refused.
  std::vector<const RunSteady*> unique;
  std::set<std::string> ids;
  std::map<std::tuple<int, double, std::uint64_t>, const RunSteady*> at;
  for (const RunSteady& r : runs) {
    if (!ids.insert(r.run_id).second) continue;
    if (r.shape_case == ShapeCase::Custom)
      throw std::invalid_argument("report: run " + r.run_id +
                                  " is of case CUSTOM; the figures compare cases A and B");
    if (!std::isfinite(r.size_span))
      throw std::invalid_argument("report: run " + r.run_id + " has the size span " +
                                  num(r.size_span));
    const auto key = std::make_tuple(static_cast<int>(r.shape_case), r.size_span, r.seed);
    const auto [it, inserted] = at.emplace(key, &r);
    if (!inserted)
      throw std::invalid_argument("report: runs " + it->second->run_id + " and " + r.run_id +
                                  " are both case " + to_string(r.shape_case) + ", S " +
                                  num(r.size_span, 3) + ", seed " + std::to_string(r.seed) +
                                  ": report studies that differ only in their cases and spans");
    unique.push_back(&r);
  }

  std::vector<Figure> figures;
  for (const Descriptor& d : descriptors()) {
    Figure fig;
    fig.id = d.id;
    fig.title = d.title;
    fig.y_label = d.y_label;
    // (case, S) -> the runs' means and window deviations.
    std::map<std::pair<int, double>, std::vector<MeanStd>> groups;
    for (const RunSteady* r : unique) {
      const MeanStd v = r->*d.field;
      if (!std::isfinite(v.mean) || !std::isfinite(v.std))
        throw std::invalid_argument("report: run " + r->run_id + " has a non-finite " + d.id);
      groups[{static_cast<int>(r->shape_case), r->size_span}].push_back(v);
    }
    bool single = false, several = false;
    for (const auto& [key, values] : groups) {
      FigurePoint p;
      p.shape_case = static_cast<ShapeCase>(key.first);
      p.size_span = key.second;
      p.runs = static_cast<int>(values.size());
      for (const MeanStd& v : values)
        p.mean += v.mean / p.runs;
      if (p.runs >= 2) {
        double ss = 0.0;
        for (const MeanStd& v : values)
          ss += (v.mean - p.mean) * (v.mean - p.mean);
        p.error = 2.0 * std::sqrt(ss / (p.runs - 1) / p.runs);
        several = true;
      } else {
        p.error = 2.0 * values.front().std;
        single = true;
      }
      fig.points.push_back(p);
    }
    fig.error_kind =
        several && !single ? "Bars: twice the standard error of the mean over the seeds"
        : single && !several
            ? "Bars: twice the standard deviation over the steady window of the one run (its "
              "fluctuation in time, not the scatter between samples)"
            : "Bars: twice the standard error over the seeds where there are several, else "
              "twice the one run's standard deviation over its steady window";
    for (const Claim& c : d.claims) {
      fig.trends.push_back(check(c, fig.points));
      if (c.kind == Claim::Value)
        fig.references.push_back({c.at, c.value, c.text, c.shape_case == ShapeCase::A ? 0 : 1});
    }
    std::vector<XySeries> series(2);
    series[0].label = "case A";
    series[1].label = "case B";
    fig.csv = "case,size_span,runs,mean,error\n";
    for (const FigurePoint& p : fig.points) {
      series[p.shape_case == ShapeCase::A ? 0 : 1].points.push_back({p.size_span, p.mean, p.error});
      fig.csv += std::string(to_string(p.shape_case)) + "," + num(p.size_span, 3) + "," +
                 std::to_string(p.runs) + "," + exact(p.mean) + "," + exact(p.error) + "\n";
    }
    XyPlotOptions options;
    options.title = fig.title;
    options.x_label = "size span S";
    options.y_label = fig.y_label;
    fig.svg = xy_plot_svg(series, fig.references, options);
    figures.push_back(std::move(fig));
  }
  return figures;
}

}  // namespace granular::report
