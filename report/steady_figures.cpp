#include "report/steady_figures.hpp"

#include <cmath>
#include <map>
#include <stdexcept>

#include "report/trend_check.hpp"

namespace granular::report {

namespace {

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
       {{K::Increases, 0, 0, 0, "case A: the solid fraction increases with S"},
        {K::MinimumNear, 1, 0.4, 0,
         "case B: the solid fraction varies parabolically, lowest near S = 0.4"},
        {K::Value, 1, 0.4, 0.80, "case B: solid fraction about 0.80 at S = 0.4"}}},
      {"q_over_p",
       "Shear strength q/p at the steady state against S (paper Fig. 6)",
       "q/p",
       &RunSteady::q_over_p,
       {{K::Decreases, 0, 0, 0, "case A: q/p decreases with S"},
        {K::Increases, 1, 0, 0, "case B: q/p barely increases with S"},
        {K::Value, 1, 0.0, 0.424, "case B: q/p about 0.424 at S = 0"},
        {K::Value, 1, 0.9, 0.46, "case B: q/p about 0.46 at S = 0.9"}}},
      {"coordination",
       "Coordination number Z against S (paper Fig. 8)",
       "Z",
       &RunSteady::coordination,
       {{K::Decreases, 0, 0, 0, "case A: Z decreases with S"},
        {K::Increases, 1, 0, 0, "case B: Z slowly increases with S"}}},
      {"floating_fraction",
       "Proportion of floating grains c0 against S (paper Fig. 10a)",
       "c0",
       &RunSteady::floating_fraction,
       {{K::Increases, 0, 0, 0, "case A: c0 increases with S"},
        {K::MinimumNear, 1, 0.6, 0, "case B: c0 decreases with S to a minimum near S = 0.6"}}},
  };
}

}  // namespace

std::vector<Figure> steady_figures(const std::vector<RunSteady>& runs) {
  std::vector<const RunKey*> keys;
  for (const RunSteady& r : runs)
    keys.push_back(&r);
  std::vector<const RunSteady*> unique;
  for (const std::size_t i : distinct_runs(keys))
    unique.push_back(&runs[i]);

  std::vector<Figure> figures;
  for (const Descriptor& d : descriptors()) {
    Figure fig;
    fig.id = d.id;
    fig.title = d.title;
    fig.section = "The steady state against the size span";
    fig.x_label = "size span S";
    fig.y_label = d.y_label;
    fig.series = {{"case A", "A"}, {"case B", "B"}};
    // (case, S) -> the runs' means and window deviations.
    std::map<std::pair<int, double>, std::vector<MeanStd>> groups;
    for (const RunSteady* r : unique) {
      const MeanStd v = r->*d.field;
      if (!std::isfinite(v.mean) || !std::isfinite(v.std))
        throw std::invalid_argument("report: run " + r->run_id + " has a non-finite " + d.id);
      groups[{r->shape_case == ShapeCase::A ? 0 : 1, r->size_span}].push_back(v);
    }
    for (const auto& [key, values] : groups)
      fig.points.push_back(make_point(key.first, key.second, values));
    fig.error_kind = error_kind_text(fig.points);
    for (const Claim& c : d.claims) {
      fig.trends.push_back(check(c, fig.points));
      if (c.kind == Claim::Value) fig.references.push_back({c.at, c.value, c.text, c.series});
    }
    draw_xy(fig);
    figures.push_back(std::move(fig));
  }
  return figures;
}

}  // namespace granular::report
