#include "report/scaling_figures.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>
#include <tuple>

namespace granular::report {

namespace {

struct Quantity {
  const char* id;     // the figure's id after "scaling_", and the table's column
  const char* label;  // the y axis's and the table's
  MeanStd ScalingValues::*field;
  bool micro;  // from the window's analysis
};

const std::vector<Quantity>& quantities() {
  static const std::vector<Quantity> q = {
      {"q_over_p", "q/p", &ScalingValues::q_over_p, false},
      {"solid_fraction", "solid fraction", &ScalingValues::solid_fraction, false},
      {"coordination", "Z", &ScalingValues::coordination, false},
      {"floating_fraction", "c0", &ScalingValues::floating_fraction, false},
      {"a_branch", "a_B", &ScalingValues::a_branch, true},
      {"a_radial", "a_fn", &ScalingValues::a_radial, true},
      {"a_orthoradial", "a_ft", &ScalingValues::a_orthoradial, true},
      {"a_length", "a_l", &ScalingValues::a_length, true},
  };
  return q;
}

int method_index(const std::string& key) {
  const auto& keys = scaling_method_keys();
  const auto at = std::find(keys.begin(), keys.end(), key);
  if (at == keys.end())
    throw std::invalid_argument("report: unknown scaling method \"" + key + "\"");
  return static_cast<int>(at - keys.begin());
}

// (case, S): the series of the figures.
using Place = std::pair<int, double>;

std::string place_label(const Place& p) {
  return std::string("case ") + (p.first == 0 ? "A" : "B") + ", S = " + fixed_text(p.second, 3);
}

// The paired differences of one quantity at one (case, S, method), as make_point takes them:
// the difference, and the root sum of the two windows' squared deviations.
std::vector<MeanStd> differences(const std::vector<const ScaledPair*>& pairs, const Quantity& q) {
  std::vector<MeanStd> out;
  for (const ScaledPair* p : pairs) {
    const MeanStd s = p->scaled.*q.field, r = p->prototype.*q.field;
    out.push_back({s.mean - r.mean, std::hypot(s.std, r.std)});
  }
  return out;
}

double mean_of(const std::vector<const ScaledPair*>& pairs, const Quantity& q) {
  double sum = 0.0;
  for (const ScaledPair* p : pairs)
    sum += (p->prototype.*q.field).mean;
  return sum / static_cast<double>(pairs.size());
}

void check_finite(const ScalingValues& v, const Quantity& q) {
  const MeanStd m = v.*q.field;
  if (!std::isfinite(m.mean) || !std::isfinite(m.std))
    throw std::invalid_argument("report: run " + v.run_id + " has a non-finite " + q.id);
}

}  // namespace

const std::vector<std::string>& scaling_method_keys() {
  static const std::vector<std::string> keys = {
      "scalping-kept", "scalping-redrawn", "replacement-kept", "replacement-redrawn", "parallel"};
  return keys;
}

std::string scaling_method_label(const std::string& key) {
  if (key == "parallel") return "parallel gradation";
  const std::size_t dash = key.find('-');
  if (dash == std::string::npos) return key;
  return key.substr(0, dash) + ", shapes " + key.substr(dash + 1);
}

std::vector<Figure> scaling_figures(const std::vector<ScaledPair>& pairs) {
  if (pairs.empty()) throw std::invalid_argument("report: no scaled run with its prototype");
  const bool micro = std::all_of(pairs.begin(), pairs.end(), [](const ScaledPair& p) {
    return p.prototype.micro && p.scaled.micro;
  });
  // (place, method) -> its pairs; one pair per seed.
  std::map<std::pair<Place, int>, std::vector<const ScaledPair*>> groups;
  std::map<std::tuple<int, double, std::uint64_t, int>, const ScaledPair*> seen;
  for (const ScaledPair& p : pairs) {
    if (p.shape_case == ShapeCase::Custom)
      throw std::invalid_argument("report: the prototype of run " + p.scaled.run_id +
                                  " is of case CUSTOM (a scaling study's are A or B)");
    if (!std::isfinite(p.size_span))
      throw std::invalid_argument("report: the prototype of run " + p.scaled.run_id +
                                  " has a non-finite size span");
    const int m = method_index(p.method);
    const int c = p.shape_case == ShapeCase::A ? 0 : 1;
    const auto [at, fresh] = seen.emplace(std::tuple{c, p.size_span, p.seed, m}, &p);
    if (!fresh) {
      if (at->second->scaled.run_id == p.scaled.run_id &&
          at->second->prototype.run_id == p.prototype.run_id)
        continue;  // the same runs given twice
      throw std::invalid_argument("report: runs " + at->second->scaled.run_id + " (prototype " +
                                  at->second->prototype.run_id + ") and " + p.scaled.run_id +
                                  " (prototype " + p.prototype.run_id + ") are both " + p.method +
                                  " of " + place_label({c, p.size_span}) + ", seed " +
                                  std::to_string(p.seed));
    }
    for (const Quantity& q : quantities()) {
      if (q.micro && !micro) continue;
      check_finite(p.prototype, q);
      check_finite(p.scaled, q);
    }
    groups[{{c, p.size_span}, m}].push_back(&p);
  }
  std::vector<Place> places;
  for (const auto& [key, unused] : groups)
    if (places.empty() || places.back() != key.first) places.push_back(key.first);

  std::string legend;
  for (std::size_t i = 0; i < scaling_method_keys().size(); ++i)
    legend += (i ? "; " : "") + std::to_string(i + 1) + " " +
              scaling_method_label(scaling_method_keys()[i]);

  std::vector<Figure> figures(1);
  figures.reserve(1 + quantities().size());  // `table` stays valid
  Figure& table = figures.front();
  table.id = "scaling_errors";
  table.title =
      "Each scaled sample's steady state minus its prototype's, paired by seed (mean "
      "+- twice the standard error; the relative error against the prototype's mean "
      "in brackets)";
  table.section = "Scaling methods";
  table.table_header = {"case, S", "method", "seeds"};
  table.csv = "case,size_span,method,quantity,seeds,prototype,difference,error,relative\n";
  for (const Quantity& q : quantities())
    if (!q.micro || micro) table.table_header.push_back(std::string("d ") + q.label);
  for (const auto& [key, group] : groups) {
    const auto& [place, m] = key;
    std::vector<std::string> row = {place_label(place),
                                    scaling_method_label(scaling_method_keys()[m]),
                                    std::to_string(group.size())};
    for (const Quantity& q : quantities()) {
      if (q.micro && !micro) continue;
      const FigurePoint d = make_point(0, 0.0, differences(group, q));
      const double reference = mean_of(group, q);
      const double relative = reference != 0.0 ? d.mean / std::abs(reference) : NAN;
      row.push_back(fixed_text(d.mean, 4) + " +- " + fixed_text(d.error, 4) +
                    (std::isfinite(relative) ? " (" + fixed_text(100.0 * relative, 1) + " %)"
                                             : std::string()));
      table.csv += std::string(place.first == 0 ? "A" : "B") + "," + exact_text(place.second) +
                   "," + scaling_method_keys()[m] + "," + q.id + "," +
                   std::to_string(group.size()) + "," + exact_text(reference) + "," +
                   exact_text(d.mean) + "," + exact_text(d.error) + "," +
                   (std::isfinite(relative) ? exact_text(relative) : std::string()) + "\n";
    }
    table.table_rows.push_back(std::move(row));
  }

  for (const Quantity& q : quantities()) {
    if (q.micro && !micro) continue;
    Figure fig;
    fig.id = std::string("scaling_") + q.id;
    fig.title = std::string("Scaling methods: ") + q.label + ", scaled minus prototype";
    fig.note =
        "Each scaled sample's steady value minus its prototype's, paired by seed. Methods: " +
        legend + ".";
    fig.section = "Scaling methods";
    fig.x_label = "scaling method (1 to 5)";
    fig.y_label = std::string("difference in ") + q.label;
    fig.x_column = "method";
    fig.series_column = "prototype";
    for (const Place& p : places)
      fig.series.push_back(
          {place_label(p), std::string(p.first == 0 ? "A" : "B") + "-S" + fixed_text(p.second, 3)});
    for (const auto& [key, group] : groups) {
      const auto& [place, m] = key;
      const int series =
          static_cast<int>(std::find(places.begin(), places.end(), place) - places.begin());
      fig.points.push_back(make_point(series, m + 1, differences(group, q)));
      if (q.field != &ScalingValues::q_over_p) continue;
      const FigurePoint& d = fig.points.back();
      TrendCheck t;
      t.claim = place_label(place) + ", " + scaling_method_label(scaling_method_keys()[m]) +
                ": q/p as the prototype's";
      t.verdict = std::abs(d.mean) <= d.error ? Verdict::Agrees : Verdict::Differs;
      t.detail = "difference " + fixed_text(d.mean, 4) + " +- " + fixed_text(d.error, 4) +
                 " over " + std::to_string(d.runs) + (d.runs == 1 ? " seed" : " seeds") +
                 " (prototype " + fixed_text(mean_of(group, q), 4) + ")";
      fig.trends.push_back(std::move(t));
    }
    fig.error_kind = error_kind_text(fig.points);
    draw_xy(fig);
    figures.push_back(std::move(fig));
  }
  return figures;
}

}  // namespace granular::report
