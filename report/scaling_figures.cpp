#include "report/scaling_figures.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>
#include <tuple>

#include "protocol/scaled_samples.hpp"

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

// (study, case, S): the series of the figures.
struct Place {
  int shape_case = 0;  // 0 A, 1 B
  double size_span = 0.0;
  std::string study;
  auto operator<=>(const Place&) const = default;
  bool operator==(const Place&) const = default;
};

// "case A, S = 0.600", and the study where the pairs come from several.
std::string place_label(const Place& p, bool with_study) {
  return std::string("case ") + (p.shape_case == 0 ? "A" : "B") +
         ", S = " + fixed_text(p.size_span, 3) +
         (with_study ? " (" + p.study + ")" : std::string());
}

// The CSV's: "A-S0.600", or "A-S0.600-STUDY".
std::string place_key(const Place& p, bool with_study) {
  return std::string(p.shape_case == 0 ? "A" : "B") + "-S" + fixed_text(p.size_span, 3) +
         (with_study ? "-" + p.study : std::string());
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
  // scaled_samples' order (protocol/scaled_samples.hpp), the names its runs end with.
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> k;
    for (const ScalingMethod m : {ScalingMethod::Scalping, ScalingMethod::Replacement})
      for (const ScaledShapes shapes : {ScaledShapes::Kept, ScaledShapes::Redrawn})
        k.push_back(ScaledSample{m, shapes, {}, 1.0}.key());
    k.push_back(ScaledSample{ScalingMethod::Parallel, ScaledShapes::Kept, {}, 1.0}.key());
    return k;
  }();
  return keys;
}

std::string scaling_method_label(const std::string& key) {
  for (const ScalingMethod m :
       {ScalingMethod::Scalping, ScalingMethod::Replacement, ScalingMethod::Parallel})
    for (const ScaledShapes shapes : {ScaledShapes::Kept, ScaledShapes::Redrawn}) {
      const ScaledSample sample{m, shapes, {}, 1.0};
      if (sample.key() == key) return sample.label();
    }
  return key;
}

std::vector<Figure> scaling_figures(const std::vector<ScaledPair>& pairs) {
  if (pairs.empty()) throw std::invalid_argument("report: no scaled run with its prototype");
  const bool micro = std::all_of(pairs.begin(), pairs.end(), [](const ScaledPair& p) {
    return p.prototype.micro && p.scaled.micro;
  });
  // (place, method) -> its pairs; one pair per seed.
  std::map<std::pair<Place, int>, std::vector<const ScaledPair*>> groups;
  std::map<std::pair<Place, std::pair<std::uint64_t, int>>, const ScaledPair*> seen;
  std::map<std::pair<int, double>, std::set<std::string>> studies_at;
  for (const ScaledPair& p : pairs) {
    if (p.shape_case == ShapeCase::Custom)
      throw std::invalid_argument("report: the prototype of run " + p.scaled.run_id +
                                  " is of case CUSTOM (a scaling study's are A or B)");
    if (!std::isfinite(p.size_span))
      throw std::invalid_argument("report: the prototype of run " + p.scaled.run_id +
                                  " has a non-finite size span");
    const int m = method_index(p.method);
    const int c = p.shape_case == ShapeCase::A ? 0 : 1;
    const Place place{c, p.size_span, p.study};
    const auto [at, fresh] = seen.emplace(std::pair{place, std::pair{p.seed, m}}, &p);
    if (!fresh) {
      if (at->second->scaled.run_id == p.scaled.run_id &&
          at->second->prototype.run_id == p.prototype.run_id)
        continue;  // the same runs given twice
      throw std::invalid_argument("report: runs " + at->second->scaled.run_id + " (prototype " +
                                  at->second->prototype.run_id + ") and " + p.scaled.run_id +
                                  " (prototype " + p.prototype.run_id + ") are both " + p.method +
                                  " of " + place_label(place, true) + ", seed " +
                                  std::to_string(p.seed));
    }
    for (const Quantity& q : quantities()) {
      if (q.micro && !micro) continue;
      check_finite(p.prototype, q);
      check_finite(p.scaled, q);
    }
    groups[{place, m}].push_back(&p);
    studies_at[{c, p.size_span}].insert(p.study);
  }
  // A study is named where two share a case and S (two cuts, two grain counts).
  const bool with_study = std::any_of(studies_at.begin(), studies_at.end(),
                                      [](const auto& at) { return at.second.size() > 1; });
  std::vector<Place> places;
  for (const auto& [key, unused] : groups)
    if (places.empty() || !(places.back() == key.first)) places.push_back(key.first);

  std::string legend;
  for (std::size_t i = 0; i < scaling_method_keys().size(); ++i)
    legend += (i ? "; " : "") + std::to_string(i + 1) + " " +
              scaling_method_label(scaling_method_keys()[i]);

  std::vector<Figure> figures(1);
  figures.reserve(1 + quantities().size());  // `table` stays valid
  Figure& table = figures.front();
  table.id = "scaling_errors";
  const bool one_seed =
      std::any_of(groups.begin(), groups.end(), [](const auto& g) { return g.second.size() < 2; });
  table.title = std::string(
                    "Each scaled sample's steady state minus its prototype's, paired by "
                    "seed (the mean +- ") +
                (one_seed ? "twice the standard error over the seeds, or with one seed twice the "
                            "root sum of squares of the two runs' deviations over their windows"
                          : "twice the standard error over the seeds") +
                "; the relative error against the prototype's mean in brackets)";
  table.section = "Scaling methods";
  table.table_header = {"case, S", "method", "seeds"};
  table.csv = "study,case,size_span,method,quantity,seeds,prototype,difference,error,relative\n";
  for (const Quantity& q : quantities())
    if (!q.micro || micro) table.table_header.push_back(std::string("d ") + q.label);
  for (const auto& [key, group] : groups) {
    const auto& [place, m] = key;
    std::vector<std::string> row = {place_label(place, with_study),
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
      table.csv += place.study + "," + std::string(place.shape_case == 0 ? "A" : "B") + "," +
                   exact_text(place.size_span) + "," + scaling_method_keys()[m] + "," + q.id + "," +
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
      fig.series.push_back({place_label(p, with_study), place_key(p, with_study)});
    for (const auto& [key, group] : groups) {
      const auto& [place, m] = key;
      const int series =
          static_cast<int>(std::find(places.begin(), places.end(), place) - places.begin());
      fig.points.push_back(make_point(series, m + 1, differences(group, q)));
      if (q.field != &ScalingValues::q_over_p) continue;
      const FigurePoint& d = fig.points.back();
      TrendCheck t;
      t.claim = place_label(place, with_study) + ", " +
                scaling_method_label(scaling_method_keys()[m]) + ": q/p as the prototype's";
      // With one seed the bar is the runs' fluctuation in time, which says nothing of how far
      // another sample of each would be: no verdict.
      t.verdict = d.runs < 2                    ? Verdict::NotResolved
                  : std::abs(d.mean) <= d.error ? Verdict::Agrees
                                                : Verdict::Differs;
      t.detail = "difference " + fixed_text(d.mean, 4) + " +- " + fixed_text(d.error, 4) +
                 " over " + std::to_string(d.runs) + (d.runs == 1 ? " seed" : " seeds") +
                 " (prototype " + fixed_text(mean_of(group, q), 4) + ")";
      fig.trends.push_back(std::move(t));
    }
    fig.error_kind =
        one_seed ? "Bars: twice the standard error of the paired differences over the seeds; "
                   "with one seed, twice the root sum of squares of the two runs' deviations "
                   "over their windows (fluctuation in time, not the scatter between samples)"
                 : "Bars: twice the standard error of the paired differences over the seeds";
    draw_xy(fig);
    figures.push_back(std::move(fig));
  }
  return figures;
}

}  // namespace granular::report
