// The report of a scaling-method study (report/scaling_figures.hpp): the table of every paired
// difference and one figure per quantity, their points the mean over the seeds of scaled minus
// prototype with twice the standard error (twice the windows' root sum of squares with one
// seed), the CSV to the bit, the q/p verdicts following the data, the anisotropies only where
// every run has them, and bad input refused by name.
#include "report/scaling_figures.hpp"

#include <gtest/gtest.h>
#include <tinyxml2.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "report/html_report.hpp"
#include "tests/support/csv_rows.hpp"
#include "tests/support/report_figures.hpp"

namespace granular::report {
namespace {

constexpr double kSpan = 0.6;
const std::string kStudy = "st-scaling";

// The quantities in the module's order: the figure's id after "scaling_", the field.
struct Quantity {
  const char* id;
  MeanStd ScalingValues::*field;
  bool micro;
};

const std::vector<Quantity>& quantities() {
  static const std::vector<Quantity> q = {
      {"q_over_p", &ScalingValues::q_over_p, false},
      {"solid_fraction", &ScalingValues::solid_fraction, false},
      {"coordination", &ScalingValues::coordination, false},
      {"floating_fraction", &ScalingValues::floating_fraction, false},
      {"a_branch", &ScalingValues::a_branch, true},
      {"a_radial", &ScalingValues::a_radial, true},
      {"a_orthoradial", &ScalingValues::a_orthoradial, true},
      {"a_length", &ScalingValues::a_length, true},
  };
  return q;
}

const std::vector<std::string> kFigureIds = {
    "scaling_errors",       "scaling_q_over_p",          "scaling_solid_fraction",
    "scaling_coordination", "scaling_floating_fraction", "scaling_a_branch",
    "scaling_a_radial",     "scaling_a_orthoradial",     "scaling_a_length"};

std::string case_key(int c) {
  return c == 0 ? "A" : "B";
}

std::string prototype_id(int c, double s, int seed) {
  return "proto-" + case_key(c) + std::to_string(int(std::lround(s * 10))) + "-" +
         std::to_string(seed);
}

std::string scaled_id(int c, double s, int seed, int method) {
  return case_key(c) + std::to_string(int(std::lround(s * 10))) + "-" + std::to_string(seed) + "-" +
         scaling_method_keys()[std::size_t(method)];
}

// A run's value of quantity k: by case, seed and method (-1 the prototype), not linear in the
// seed, so that the paired differences scatter over the seeds.
MeanStd value(int c, int seed, int method, std::size_t k) {
  const double m = method + 2.0;  // 1 for the prototype
  const double kk = static_cast<double>(k);
  return {0.1 * (kk + 1.0) + 0.02 * c + 0.001 * m * seed * seed + 0.0003 * kk * m * (seed % 2),
          0.001 * (kk + 1.0) + 0.0002 * seed + 0.0001 * m + 0.0005 * c};
}

ScalingValues values(const std::string& id, int c, int seed, int method, bool micro) {
  ScalingValues v;
  v.run_id = id;
  v.micro = micro;
  for (std::size_t k = 0; k < quantities().size(); ++k)
    v.*quantities()[k].field = value(c, seed, method, k);
  return v;
}

ScaledPair pair(int c, double s, int seed, int method, bool micro = true) {
  ScaledPair p;
  p.shape_case = c == 0 ? ShapeCase::A : ShapeCase::B;
  p.size_span = s;
  p.seed = static_cast<std::uint64_t>(seed);
  p.method = scaling_method_keys()[std::size_t(method)];
  p.study = kStudy;
  p.prototype = values(prototype_id(c, s, seed), c, seed, -1, micro);
  p.scaled = values(scaled_id(c, s, seed, method), c, seed, method, micro);
  return p;
}

// Both cases at S = 0.6, every method, `seeds` seeds.
std::vector<ScaledPair> study(int seeds, bool micro = true) {
  std::vector<ScaledPair> pairs;
  for (int c = 0; c < 2; ++c)
    for (int seed = 1; seed <= seeds; ++seed)
      for (int m = 0; m < 5; ++m)
        pairs.push_back(pair(c, kSpan, seed, m, micro));
  return pairs;
}

// What a point should be, computed here from the pairs of (case, method).
struct Expected {
  int runs = 0;
  double mean = 0.0, error = 0.0, prototype = 0.0;
};

Expected expected(const std::vector<ScaledPair>& pairs, int c, int method,
                  MeanStd ScalingValues::*field) {
  std::vector<double> d, proto;
  std::vector<double> s_std, p_std;
  for (const ScaledPair& p : pairs)
    if ((p.shape_case == ShapeCase::A ? 0 : 1) == c &&
        p.method == scaling_method_keys()[std::size_t(method)]) {
      d.push_back((p.scaled.*field).mean - (p.prototype.*field).mean);
      proto.push_back((p.prototype.*field).mean);
      s_std.push_back((p.scaled.*field).std);
      p_std.push_back((p.prototype.*field).std);
    }
  Expected e;
  e.runs = static_cast<int>(d.size());
  if (d.empty()) return e;
  double sum = 0.0, psum = 0.0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    sum += d[i];
    psum += proto[i];
  }
  const double n = static_cast<double>(d.size());
  e.mean = sum / n;
  e.prototype = psum / n;
  if (d.size() >= 2) {
    double ss = 0.0;
    for (double x : d)
      ss += (x - e.mean) * (x - e.mean);
    const double sd = std::sqrt(ss / (n - 1.0));
    e.error = 2.0 * sd / std::sqrt(n);
  } else {
    e.error = 2.0 * std::sqrt(s_std[0] * s_std[0] + p_std[0] * p_std[0]);
  }
  return e;
}

using granular::testing::csv_rows;

std::vector<std::string> ids(const std::vector<Figure>& figures) {
  std::vector<std::string> out;
  for (const Figure& f : figures)
    out.push_back(f.id);
  return out;
}

void refused(const std::vector<ScaledPair>& pairs, const std::vector<std::string>& names) {
  try {
    scaling_figures(pairs);
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    for (const std::string& name : names)
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos)
          << "\"" << name << "\" not in: " << e.what();
  }
}

TEST(ScalingFigures, MethodKeysAndLabels) {
  EXPECT_EQ(scaling_method_keys(),
            (std::vector<std::string>{"scalping-kept", "scalping-redrawn", "replacement-kept",
                                      "replacement-redrawn", "parallel"}));
  EXPECT_EQ(scaling_method_label("scalping-kept"), "scalping, shapes kept");
  EXPECT_EQ(scaling_method_label("scalping-redrawn"), "scalping, shapes redrawn");
  EXPECT_EQ(scaling_method_label("replacement-kept"), "replacement, shapes kept");
  EXPECT_EQ(scaling_method_label("replacement-redrawn"), "replacement, shapes redrawn");
  EXPECT_EQ(scaling_method_label("parallel"), "parallel gradation");
}

TEST(ScalingFigures, EveryFigureInOrderWithTheMeanOfThePairedDifferences) {
  const std::vector<ScaledPair> pairs = study(3);
  const std::vector<Figure> figures = scaling_figures(pairs);
  ASSERT_EQ(ids(figures), kFigureIds);
  for (const Figure& f : figures)
    EXPECT_EQ(f.section, "Scaling methods") << f.id;

  for (std::size_t k = 0; k < quantities().size(); ++k) {
    const Quantity& q = quantities()[k];
    const Figure& f = figure(figures, std::string("scaling_") + q.id);
    ASSERT_EQ(f.series.size(), 2u) << f.id;
    EXPECT_EQ(f.series[0].label, "case A, S = 0.600");
    EXPECT_EQ(f.series[0].key, "A-S0.600");
    EXPECT_EQ(f.series[1].label, "case B, S = 0.600");
    EXPECT_EQ(f.series[1].key, "B-S0.600");
    EXPECT_EQ(f.x_column, "method");
    EXPECT_EQ(f.series_column, "prototype");
    EXPECT_NE(f.error_kind.find("standard error"), std::string::npos) << f.error_kind;
    EXPECT_TRUE(f.table_header.empty() && f.table_rows.empty()) << f.id;
    tinyxml2::XMLDocument doc;
    ASSERT_EQ(doc.Parse(f.svg.c_str(), f.svg.size()), tinyxml2::XML_SUCCESS) << f.id;
    // Every method's label in the note's legend.
    for (const std::string& key : scaling_method_keys())
      EXPECT_NE(f.note.find(scaling_method_label(key)), std::string::npos) << f.note;

    ASSERT_EQ(f.points.size(), 10u) << f.id;
    std::set<std::pair<int, int>> places;
    for (std::size_t i = 0; i < f.points.size(); ++i) {
      const FigurePoint& p = f.points[i];
      // A's five methods, then B's.
      EXPECT_EQ(p.series, int(i / 5)) << f.id << " " << i;
      EXPECT_EQ(p.x, double(i % 5 + 1)) << f.id << " " << i;
      const int m = int(std::lround(p.x)) - 1;
      places.insert({p.series, m});
      const Expected e = expected(pairs, p.series, m, q.field);
      EXPECT_EQ(p.runs, 3);
      EXPECT_NEAR(p.mean, e.mean, 1e-12) << f.id << " " << i;
      EXPECT_NEAR(p.error, e.error, 1e-12) << f.id << " " << i;
      EXPECT_GT(p.error, 1e-6) << "the synthetic differences scatter over the seeds";
    }
    EXPECT_EQ(places.size(), 10u);

    // The CSV: the points with every digit.
    const auto rows = csv_rows(f.csv);
    ASSERT_EQ(rows.size(), 11u) << f.csv;
    EXPECT_EQ(rows[0], (std::vector<std::string>{"prototype", "method", "runs", "mean", "error"}));
    for (std::size_t i = 1; i < rows.size(); ++i) {
      const FigurePoint& p = f.points[i - 1];
      ASSERT_EQ(rows[i].size(), 5u) << f.csv;
      EXPECT_EQ(rows[i][0], f.series[std::size_t(p.series)].key);
      EXPECT_EQ(std::stod(rows[i][1]), p.x);
      EXPECT_EQ(rows[i][2], "3");
      EXPECT_EQ(std::stod(rows[i][3]), p.mean) << f.csv;
      EXPECT_EQ(std::stod(rows[i][4]), p.error) << f.csv;
      const Expected e = expected(pairs, p.series, int(std::lround(p.x)) - 1, q.field);
      EXPECT_NEAR(std::stod(rows[i][3]), e.mean, 1e-12);
    }
    // The verdicts are the q/p figure's only.
    if (k == 0)
      EXPECT_EQ(f.trends.size(), 10u);
    else
      EXPECT_TRUE(f.trends.empty()) << f.id;
  }
}

TEST(ScalingFigures, TheTableHoldsEveryDifferenceWithThePrototypeAndTheRelativeError) {
  const std::vector<ScaledPair> pairs = study(3);
  const std::vector<Figure> figures = scaling_figures(pairs);
  const Figure& t = figure(figures, "scaling_errors");
  EXPECT_TRUE(t.svg.empty());
  EXPECT_TRUE(t.points.empty());
  EXPECT_TRUE(t.trends.empty());
  EXPECT_EQ(t.table_header,
            (std::vector<std::string>{"case, S", "method", "seeds", "d q/p", "d solid fraction",
                                      "d Z", "d c0", "d a_B", "d a_fn", "d a_ft", "d a_l"}));
  ASSERT_EQ(t.table_rows.size(), 10u);
  for (std::size_t r = 0; r < t.table_rows.size(); ++r) {
    const auto& row = t.table_rows[r];
    ASSERT_EQ(row.size(), 11u);
    const int c = int(r / 5), m = int(r % 5);
    EXPECT_EQ(row[0], std::string("case ") + case_key(c) + ", S = 0.600");
    EXPECT_EQ(row[1], scaling_method_label(scaling_method_keys()[std::size_t(m)]));
    EXPECT_EQ(row[2], "3");
    for (std::size_t k = 0; k < quantities().size(); ++k) {
      // The cell is the figure's point, rounded, with the relative error in per cent.
      const FigurePoint& p =
          figure(figures, std::string("scaling_") + quantities()[k].id).points[r];
      const Expected e = expected(pairs, c, m, quantities()[k].field);
      const std::string cell = fixed_text(p.mean, 4) + " +- " + fixed_text(p.error, 4) + " (" +
                               fixed_text(100.0 * p.mean / std::abs(e.prototype), 1) + " %)";
      EXPECT_EQ(row[3 + k], cell) << r << " " << quantities()[k].id;
    }
  }

  const auto rows = csv_rows(t.csv);
  ASSERT_EQ(rows.size(), 1u + 2u * 5u * 8u) << t.csv;
  EXPECT_EQ(t.csv.substr(0, t.csv.find('\n')),
            "study,case,size_span,method,quantity,seeds,prototype,difference,error,relative");
  std::set<std::string> seen;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].size(), 10u) << t.csv;
    EXPECT_EQ(rows[i][0], kStudy);
    const std::vector<std::string> row(rows[i].begin() + 1, rows[i].end());
    ASSERT_TRUE(row[0] == "A" || row[0] == "B") << row[0];
    const int c = row[0] == "A" ? 0 : 1;
    EXPECT_EQ(std::stod(row[1]), kSpan);
    int m = -1;
    for (std::size_t j = 0; j < scaling_method_keys().size(); ++j)
      if (scaling_method_keys()[j] == row[2]) m = int(j);
    ASSERT_GE(m, 0) << row[2];
    const Quantity* q = nullptr;
    for (const Quantity& qq : quantities())
      if (row[3] == qq.id) q = &qq;
    ASSERT_NE(q, nullptr) << row[3];
    EXPECT_TRUE(seen.insert(row[0] + row[1] + row[2] + row[3]).second) << "twice: " << row[3];
    EXPECT_EQ(row[4], "3");
    const Expected e = expected(pairs, c, m, q->field);
    const double prototype = std::stod(row[5]), difference = std::stod(row[6]),
                 error = std::stod(row[7]), relative = std::stod(row[8]);
    EXPECT_NEAR(prototype, e.prototype, 1e-12);
    EXPECT_NEAR(difference, e.mean, 1e-12);
    EXPECT_NEAR(error, e.error, 1e-12);
    EXPECT_NEAR(relative, e.mean / std::abs(e.prototype), 1e-12);
    // To the bit the figure's point.
    const FigurePoint& p =
        figure(figures, std::string("scaling_") + q->id).points[std::size_t(5 * c + m)];
    EXPECT_EQ(difference, p.mean) << q->id;
    EXPECT_EQ(error, p.error) << q->id;
    EXPECT_EQ(relative, p.mean / std::abs(prototype)) << q->id;
  }
  EXPECT_EQ(seen.size(), 80u);
}

TEST(ScalingFigures, OneSeedBarsAreTheWindowsDeviations) {
  const std::vector<ScaledPair> pairs = study(1);
  const std::vector<Figure> figures = scaling_figures(pairs);
  ASSERT_EQ(ids(figures), kFigureIds);
  for (const Quantity& q : quantities()) {
    const Figure& f = figure(figures, std::string("scaling_") + q.id);
    ASSERT_EQ(f.points.size(), 10u);
    EXPECT_NE(f.error_kind.find("with one seed, twice the root sum of squares of the two runs'"),
              std::string::npos)
        << f.error_kind;
    for (const FigurePoint& p : f.points) {
      const int m = int(std::lround(p.x)) - 1;
      const ScaledPair* pp = nullptr;
      for (const ScaledPair& x : pairs)
        if ((x.shape_case == ShapeCase::A ? 0 : 1) == p.series &&
            x.method == scaling_method_keys()[std::size_t(m)])
          pp = &x;
      ASSERT_NE(pp, nullptr);
      const MeanStd s = pp->scaled.*q.field, r = pp->prototype.*q.field;
      EXPECT_EQ(p.runs, 1);
      EXPECT_NEAR(p.mean, s.mean - r.mean, 1e-15);
      EXPECT_NEAR(p.error, 2.0 * std::hypot(s.std, r.std), 1e-15) << q.id;
      EXPECT_NEAR(p.error, expected(pairs, p.series, m, q.field).error, 1e-15);
      EXPECT_GT(p.error, 2.0 * std::max(s.std, r.std)) << "both windows count";
    }
  }
  // The trend's detail says one seed, and one seed gives no verdict: its bar is the runs'
  // fluctuation in time.
  const TrendCheck& t =
      trend(figure(figures, "scaling_q_over_p"), "case B, S = 0.600, parallel gradation");
  EXPECT_NE(t.detail.find("over 1 seed "), std::string::npos) << t.detail;
  for (const TrendCheck& each : figure(figures, "scaling_q_over_p").trends)
    EXPECT_EQ(each.verdict, Verdict::NotResolved) << each.claim;
  EXPECT_NE(figures[0].title.find("with one seed"), std::string::npos) << figures[0].title;
}

// Two scaling studies of one case and S (two cuts): two series, each named by its study, and
// their pairs kept apart.
TEST(ScalingFigures, TwoStudiesOfOnePlaceAreTwoSeries) {
  std::vector<ScaledPair> pairs = study(2);
  std::vector<ScaledPair> other = study(2);
  for (ScaledPair& p : other) {
    p.study = "st-other";
    p.scaled.run_id += "-other";
    p.prototype.run_id += "-other";
    p.scaled.q_over_p.mean += 1.0;
  }
  pairs.insert(pairs.end(), other.begin(), other.end());
  const std::vector<Figure> figures = scaling_figures(pairs);
  const Figure& f = figure(figures, "scaling_q_over_p");
  ASSERT_EQ(f.series.size(), 4u);
  std::set<std::string> labels, keys;
  for (const FigureSeries& s : f.series) {
    labels.insert(s.label);
    keys.insert(s.key);
  }
  EXPECT_EQ(labels.count("case A, S = 0.600 (st-other)"), 1u);
  EXPECT_EQ(labels.count("case A, S = 0.600 (st-scaling)"), 1u);
  EXPECT_EQ(keys.count("A-S0.600-st-other"), 1u);
  EXPECT_EQ(keys.size(), 4u);
  ASSERT_EQ(f.points.size(), 20u);
  for (const FigurePoint& p : f.points)
    EXPECT_EQ(p.runs, 2);
  // The shifted study's points are 1 above the other's, method by method.
  int shifted = 0;
  for (std::size_t i = 0; i < f.series.size(); ++i)
    if (f.series[i].key.find("st-other") != std::string::npos)
      for (const FigurePoint& p : f.points)
        if (p.series == int(i)) {
          for (const FigurePoint& q : f.points)
            if (q.x == p.x && f.series[std::size_t(q.series)].key ==
                                  f.series[i].key.substr(0, 8) + "-st-scaling") {
              EXPECT_NEAR(p.mean - q.mean, 1.0, 1e-12);
              ++shifted;
            }
        }
  EXPECT_EQ(shifted, 10);
  EXPECT_EQ(figures[0].table_rows.size(), 20u);

  // One study per case, as `campaign scaling` makes them: no study in the names.
  std::vector<ScaledPair> apart = study(2);
  for (ScaledPair& p : apart)
    if (p.shape_case == ShapeCase::B) p.study = "st-case-b";
  const std::vector<Figure> apart_figures = scaling_figures(apart);
  const Figure& g = figure(apart_figures, "scaling_q_over_p");
  ASSERT_EQ(g.series.size(), 2u);
  EXPECT_EQ(g.series[0].label, "case A, S = 0.600");
  EXPECT_EQ(g.series[1].key, "B-S0.600");
}

TEST(ScalingFigures, WithoutTheAnisotropiesOnlyTheSteadyQuantities) {
  // One pair of all without its window's analysis: the anisotropies left out for every pair,
  // and their values not looked at (NaN there accepted).
  std::vector<ScaledPair> pairs = study(3);
  pairs[7].scaled.micro = false;
  for (ScaledPair& p : pairs)
    p.scaled.a_radial.mean = std::nan("");
  const std::vector<Figure> figures = scaling_figures(pairs);
  EXPECT_EQ(ids(figures), (std::vector<std::string>{
                              "scaling_errors", "scaling_q_over_p", "scaling_solid_fraction",
                              "scaling_coordination", "scaling_floating_fraction"}));
  const Figure& t = figure(figures, "scaling_errors");
  EXPECT_EQ(t.table_header, (std::vector<std::string>{"case, S", "method", "seeds", "d q/p",
                                                      "d solid fraction", "d Z", "d c0"}));
  ASSERT_EQ(t.table_rows.size(), 10u);
  for (const auto& row : t.table_rows)
    EXPECT_EQ(row.size(), 7u);
  const auto rows = csv_rows(t.csv);
  ASSERT_EQ(rows.size(), 1u + 2u * 5u * 4u);
  for (std::size_t i = 1; i < rows.size(); ++i)
    EXPECT_EQ(rows[i][3].rfind("a_", 0), std::string::npos) << rows[i][3];
  // The prototype without it does the same.
  pairs = study(2);
  pairs.back().prototype.micro = false;
  EXPECT_EQ(scaling_figures(pairs).size(), 5u);
}

// Pairs of both cases, every method, 3 seeds, whose q/p differences are given by
// diff(case, method, seed); the prototypes' q/p 0.5.
std::vector<ScaledPair> q_over_p_study(const std::function<double(int, int, int)>& diff) {
  std::vector<ScaledPair> pairs = study(3);
  for (ScaledPair& p : pairs) {
    const int c = p.shape_case == ShapeCase::A ? 0 : 1;
    int m = 0;
    while (scaling_method_keys()[std::size_t(m)] != p.method)
      ++m;
    p.prototype.q_over_p = {0.5, 0.01};
    p.scaled.q_over_p = {0.5 + diff(c, m, int(p.seed)), 0.01};
  }
  return pairs;
}

TEST(ScalingFigures, QOverPVerdictsFollowTheData) {
  // Case A: every method's q/p within its bar (differences -0.01, 0, 0.01: mean 0); case B:
  // the methods that discard the size classes (scalping, replacement) 0.1 off with a scatter of
  // 0.001, parallel gradation within its bar.
  const auto pairs = q_over_p_study([](int c, int m, int seed) {
    if (c == 0 || m == 4) return 0.01 * (seed - 2);
    return 0.1 + 0.001 * (seed - 2);
  });
  const std::vector<Figure> figures = scaling_figures(pairs);
  const Figure& f = figure(figures, "scaling_q_over_p");
  ASSERT_EQ(f.trends.size(), 10u);
  std::set<std::string> claims;
  for (const TrendCheck& t : f.trends) {
    EXPECT_TRUE(claims.insert(t.claim).second) << t.claim;
    EXPECT_TRUE(t.verdict == Verdict::Agrees || t.verdict == Verdict::Differs) << t.claim;
  }
  for (int c = 0; c < 2; ++c)
    for (int m = 0; m < 5; ++m) {
      const std::string claim = "case " + case_key(c) + ", S = 0.600, " +
                                scaling_method_label(scaling_method_keys()[std::size_t(m)]) +
                                ": q/p as the prototype's";
      ASSERT_TRUE(claims.count(claim)) << claim;
      const TrendCheck& t = trend(f, claim);
      const bool differs = c == 1 && m != 4;
      EXPECT_EQ(t.verdict, differs ? Verdict::Differs : Verdict::Agrees)
          << claim << ": " << t.detail;
      const FigurePoint& p = f.points[std::size_t(5 * c + m)];
      EXPECT_EQ(t.detail, "difference " + fixed_text(p.mean, 4) + " +- " + fixed_text(p.error, 4) +
                              " over 3 seeds (prototype 0.5000)");
    }
  EXPECT_NEAR(f.points[5].mean, 0.1, 1e-12);
  EXPECT_NEAR(f.points[5].error, 2.0 * 0.001 / std::sqrt(3.0), 1e-12);

  // Near the edge: differences x, x, y have the mean (2x + y) / 3 and the bar 2 |y - x| / 3,
  // so the mean is (4x - y) / 3 beyond the bar: with x = 0.01, y = 0.041 agrees (case A,
  // 0.0203 within 0.0207) and y = 0.039 differs (case B, 0.0197 beyond 0.0193), the sign (odd
  // methods negated) not counting.
  const auto edge = q_over_p_study([](int c, int m, int seed) {
    const double sign = m % 2 ? -1.0 : 1.0;
    if (seed < 3) return sign * 0.01;
    return sign * (c == 0 ? 0.041 : 0.039);
  });
  const std::vector<Figure> edge_figures = scaling_figures(edge);
  const Figure& g = figure(edge_figures, "scaling_q_over_p");
  ASSERT_EQ(g.points.size(), 10u);
  for (std::size_t i = 0; i < g.points.size(); ++i) {
    const FigurePoint& p = g.points[i];
    const int c = int(i / 5), m = int(i % 5);
    const double y = c == 0 ? 0.041 : 0.039;
    EXPECT_NEAR(std::abs(p.mean), (0.02 + y) / 3.0, 1e-12);
    EXPECT_NEAR(p.error, 2.0 * (y - 0.01) / 3.0, 1e-12);
    EXPECT_EQ(p.mean < 0.0, m % 2 == 1);
    const TrendCheck& t = g.trends[i];
    EXPECT_EQ(t.claim.rfind("case " + case_key(c) + ", S = 0.600, " +
                                scaling_method_label(scaling_method_keys()[std::size_t(m)]),
                            0),
              0u)
        << t.claim;
    EXPECT_EQ(t.verdict, c == 0 ? Verdict::Agrees : Verdict::Differs)
        << t.claim << ": " << t.detail;
  }
}

TEST(ScalingFigures, SeveralSpansAreSeriesInOrder) {
  // Case A at S = 0.3 and 0.6, case B at 0.6; given in a scrambled order.
  std::vector<ScaledPair> pairs;
  for (int seed = 2; seed >= 1; --seed)
    for (int m = 4; m >= 0; --m) {
      pairs.push_back(pair(1, 0.6, seed, m));
      pairs.push_back(pair(0, 0.6, seed, m));
      pairs.push_back(pair(0, 0.3, seed, m));
    }
  const auto figures = scaling_figures(pairs);
  const Figure& f = figure(figures, "scaling_solid_fraction");
  ASSERT_EQ(f.series.size(), 3u);
  EXPECT_EQ(f.series[0].label, "case A, S = 0.300");
  EXPECT_EQ(f.series[1].label, "case A, S = 0.600");
  EXPECT_EQ(f.series[2].label, "case B, S = 0.600");
  ASSERT_EQ(f.points.size(), 15u);
  for (std::size_t i = 0; i < f.points.size(); ++i) {
    EXPECT_EQ(f.points[i].series, int(i / 5));
    EXPECT_EQ(f.points[i].x, double(i % 5 + 1));
    EXPECT_EQ(f.points[i].runs, 2);
  }
  const Figure& t = figure(figures, "scaling_errors");
  ASSERT_EQ(t.table_rows.size(), 15u);
  EXPECT_EQ(t.table_rows[0][0], "case A, S = 0.300");
  EXPECT_EQ(t.table_rows[14][0], "case B, S = 0.600");
  EXPECT_EQ(figure(figures, "scaling_q_over_p").trends.size(), 15u);
}

TEST(ScalingFigures, NoRelativeErrorAgainstAPrototypeOfZero) {
  std::vector<ScaledPair> pairs = study(2);
  for (ScaledPair& p : pairs)
    p.prototype.floating_fraction = {0.0, 0.001};
  const auto figures = scaling_figures(pairs);
  const Figure& t = figure(figures, "scaling_errors");
  int rows_of_c0 = 0;
  for (const auto& row : csv_rows(t.csv))  // study,case,size_span,method,quantity,...
    if (row.size() > 4 && row[4] == "floating_fraction") {
      ++rows_of_c0;
      ASSERT_EQ(row.size(), 10u);
      EXPECT_EQ(std::stod(row[6]), 0.0);
      EXPECT_EQ(row[9], "") << "no relative error against 0";
    } else if (row.size() > 4 && row[4] != "quantity") {
      EXPECT_NE(row[9], "") << row[4];
    }
  EXPECT_EQ(rows_of_c0, 10);
  // In the HTML table: the difference without the bracket. c0 is the seventh column.
  for (const auto& row : t.table_rows) {
    EXPECT_EQ(row[6].find('%'), std::string::npos) << row[6];
    EXPECT_NE(row[3].find(" %)"), std::string::npos) << row[3];
  }
}

TEST(ScalingFigures, BadInputIsRefusedByName) {
  refused({}, {"no scaled run"});

  std::vector<ScaledPair> pairs = study(2);
  pairs[3].method = "scalping-foo";
  refused(pairs, {"scalping-foo"});

  pairs = study(2);
  pairs[4].scaled.solid_fraction.mean = std::nan("");
  refused(pairs, {pairs[4].scaled.run_id, "solid_fraction"});
  pairs = study(2);
  pairs[6].prototype.a_length.std = std::numeric_limits<double>::infinity();
  refused(pairs, {pairs[6].prototype.run_id, "a_length"});

  // Two different scaled runs of one (case, S, seed, method).
  pairs = study(2);
  ScaledPair other = pairs[2];
  other.scaled.run_id = "run-other";
  pairs.push_back(other);
  refused(pairs, {pairs[2].scaled.run_id, "run-other"});
  // The same scaled run beside another prototype is not the same pair either.
  pairs = study(2);
  other = pairs[5];
  other.prototype.run_id = "proto-other";
  pairs.push_back(other);
  refused(pairs, {pairs[5].scaled.run_id});

  pairs = study(1);
  pairs[0].shape_case = ShapeCase::Custom;
  refused(pairs, {pairs[0].scaled.run_id, "CUSTOM"});
  pairs = study(1);
  pairs[1].size_span = std::nan("");
  refused(pairs, {pairs[1].scaled.run_id});
}

TEST(ScalingFigures, ThePairGivenTwiceCountsOnce) {
  const std::vector<ScaledPair> once = study(3);
  std::vector<ScaledPair> twice = once;
  twice.push_back(once[0]);
  twice.push_back(once[13]);
  twice.insert(twice.begin(), once[22]);
  const auto a = scaling_figures(once), b = scaling_figures(twice);
  ASSERT_EQ(ids(a), ids(b));
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].csv, b[i].csv) << a[i].id;
    EXPECT_EQ(a[i].table_rows, b[i].table_rows) << a[i].id;
    ASSERT_EQ(a[i].points.size(), b[i].points.size());
    for (const FigurePoint& p : b[i].points)
      EXPECT_EQ(p.runs, 3) << b[i].id;
  }
}

TEST(ScalingFigures, TheHtmlReportShowsTheTableAndThePictures) {
  const auto figures = scaling_figures(study(2));
  ReportContext context;
  const std::string html = report_html(context, figures);
  std::size_t tables = 0, svgs = 0;
  for (std::size_t at = html.find("<table class=\"data\">"); at != std::string::npos;
       at = html.find("<table class=\"data\">", at + 1))
    ++tables;
  for (std::size_t at = html.find("<svg"); at != std::string::npos; at = html.find("<svg", at + 1))
    ++svgs;
  EXPECT_EQ(tables, 1u);
  EXPECT_EQ(svgs, figures.size() - 1);
  const std::size_t table = html.find("<figure id=\"scaling_errors\">");
  ASSERT_NE(table, std::string::npos);
  const std::string errors = html.substr(table, html.find("</figure>", table) - table);
  EXPECT_EQ(errors.find("<svg"), std::string::npos);
  EXPECT_NE(errors.find("<th>d a_l</th>"), std::string::npos);
  EXPECT_NE(errors.find("<td>case B, S = 0.600</td><td>parallel gradation</td><td>2</td>"),
            std::string::npos);
  EXPECT_NE(errors.find("href=\"scaling_errors.csv\""), std::string::npos);
  // The q/p verdicts in the trends' table.
  EXPECT_NE(html.find("case A, S = 0.600, scalping, shapes kept: q/p as the prototype's"),
            std::string::npos);
}

}  // namespace
}  // namespace granular::report
