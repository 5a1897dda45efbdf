#include "analysis/analysis_json.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace granular {

namespace {

using json = nlohmann::json;

bool has(AnalysisSection set, AnalysisSection s) {
  return (static_cast<unsigned>(set) & static_cast<unsigned>(s)) != 0;
}

// nlohmann writes NaN as null already; this keeps it null in the json value too, so a reader
// of the value (not only of the text) sees "not determined".
json number(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

json numbers(const std::vector<double>& v) {
  json out = json::array();
  for (double x : v)
    out.push_back(number(x));
  return out;
}

json stress_json(const StressState& s) {
  return {{"xx", number(s.xx)},
          {"yy", number(s.yy)},
          {"xy", number(s.xy)},
          {"yx", number(s.yx)},
          {"p", number(s.p)},
          {"q", number(s.q)},
          {"q_over_p", number(s.q_over_p())},
          {"major_angle", number(s.major_angle)}};
}

json fabric_json(const Anisotropies& moments, const Anisotropies& least_squares, FitMethod fit,
                 double sum, double root, double measured) {
  return {{"fit", to_string(fit)},
          {"moments", to_json(moments)},
          {"least_squares", to_json(least_squares)},
          {"q_over_p_sum", number(sum)},
          {"q_over_p_root", number(root)},
          {"q_over_p_measured", number(measured)}};
}

}  // namespace

AnalysisSection analysis_section_from_string(std::string_view text) {
  if (text == "all") return AnalysisSection::All;
  if (text == "stress") return AnalysisSection::Stress;
  if (text == "fabric") return AnalysisSection::Fabric;
  if (text == "classes") return AnalysisSection::Classes;
  if (text == "orientation") return AnalysisSection::Orientation;
  throw std::invalid_argument("analysis section '" + std::string(text) +
                              "' is not one of all, stress, fabric, classes, orientation");
}

json to_json(const FourierFit& f) {
  return {{"mean", number(f.mean)}, {"a", number(f.a)}, {"theta", number(f.theta)}};
}

json to_json(const Anisotropies& a) {
  return {{"branch", to_json(a.branch)},
          {"radial_force", to_json(a.radial_force)},
          {"orthoradial_force", to_json(a.orthoradial_force)},
          {"length", to_json(a.length)},
          {"q_over_p_sum", number(a.q_over_p_sum())},
          {"q_over_p_root", number(a.q_over_p_root())}};
}

json to_json(const AngularDistributions& d) {
  std::vector<double> theta(static_cast<std::size_t>(d.bins));
  for (int k = 0; k < d.bins; ++k)
    theta[k] = d.centre(k);
  return {{"bins", d.bins},
          {"theta", numbers(theta)},
          {"count", numbers(d.count)},
          {"probability", numbers(d.probability)},
          {"radial_force", numbers(d.radial_force)},
          {"orthoradial_force", numbers(d.orthoradial_force)},
          {"length", numbers(d.length)}};
}

json to_json(const GrainOrientation& o) {
  return {{"grains", o.grains},
          {"mean_angle", number(o.mean_angle)},
          {"order", number(o.order)},
          {"mean_inclination", number(o.mean_inclination)},
          {"tensor", {{"xx", number(o.txx)}, {"xy", number(o.txy)}, {"yy", number(o.tyy)}}},
          {"distribution", numbers(o.distribution)}};
}

json to_json(const ClassAnalysis& c) {
  return {{"lambda_low", c.lambda_low},
          {"lambda_high", c.lambda_high},
          {"grains", c.grains},
          {"floating", c.floating},
          {"area_fraction", number(c.area_fraction)},
          {"coordination", number(c.coordination)},
          {"floating_fraction", number(c.floating_fraction)},
          {"p", number(c.p)},
          {"q", number(c.q)},
          {"q_own", number(c.q_own)},
          {"q_over_p", number(c.q_over_p)},
          {"orientation", number(c.orientation)},
          {"orientation_order", number(c.orientation_order)}};
}

json to_json(const AnalysisOptions& o) {
  return {{"bins", o.bins},
          {"class_width", o.class_width},
          {"class_top", o.class_top},
          {"force_threshold", o.force_threshold},
          {"fit", to_string(o.fit)}};
}

json to_json(const FrameAnalysis& a, AnalysisSection sections) {
  json j = {{"step", a.step}, {"time", a.time}, {"strain", a.strain}, {"grains", a.grains}};
  if (has(sections, AnalysisSection::Stress)) {
    j["solid_fraction"] = number(a.solid_fraction);
    j["stress"] = stress_json(a.stress);
    j["particle_stress"] = stress_json(a.particle_stress);
    j["connectivity"] = {{"contact_points", a.contact_points},
                         {"active_points", a.active_points},
                         {"active_branches", a.active_branches},
                         {"active_wall_contacts", a.active_wall_contacts},
                         {"floating", a.floating},
                         {"carrying_pairs", a.carrying_pairs},
                         {"coordination", number(a.coordination)},
                         {"floating_fraction", number(a.floating_fraction)}};
  }
  if (has(sections, AnalysisSection::Fabric)) {
    j["fabric"] = fabric_json(a.moments, a.least_squares, a.fit, a.q_over_p_sum, a.q_over_p_root,
                              a.stress.q_over_p());
    j["distributions"] = to_json(a.distributions);
  }
  if (has(sections, AnalysisSection::Classes)) {
    json c = json::array();
    for (const ClassAnalysis& k : a.classes)
      c.push_back(to_json(k));
    j["classes"] = c;
  }
  if (has(sections, AnalysisSection::Orientation)) j["orientation"] = to_json(a.orientation);
  return j;
}

json scalars_json(const FrameAnalysis& a) {
  json j = json::object();
  for_each_scalar(a, [&](const std::string& name, double v, ScalarKind) { j[name] = number(v); });
  return j;
}

json to_json(const WindowAnalysis& w, AnalysisSection sections, bool per_frame) {
  json j = {{"frames", w.frames},
            {"first_step", w.first_step},
            {"last_step", w.last_step},
            {"strain_from", w.strain_from},
            {"strain_to", w.strain_to}};
  json s = json::object();
  for (const ScalarStat& st : w.scalars)
    s[st.name] = {{"mean", number(st.mean)}, {"std", number(st.std)}};
  j["scalars"] = s;
  if (has(sections, AnalysisSection::Fabric)) {
    const ScalarStat& qp = w.scalar("q_over_p");
    j["fabric"] =
        fabric_json(w.moments, w.least_squares, w.fit, w.q_over_p_sum, w.q_over_p_root, qp.mean);
    j["distributions"] = to_json(w.distributions);
  }
  if (has(sections, AnalysisSection::Orientation)) j["orientation"] = to_json(w.orientation);
  // The classes' ranges ("class.K." above is the K-th): the same in every frame of a window.
  if (has(sections, AnalysisSection::Classes) && !w.per_frame.empty()) {
    json c = json::array();
    for (const ClassAnalysis& k : w.per_frame.front().classes)
      c.push_back(
          {{"lambda_low", k.lambda_low}, {"lambda_high", k.lambda_high}, {"grains", k.grains}});
    j["classes"] = c;
  }
  if (per_frame) {
    json f = json::array();
    for (const FrameAnalysis& a : w.per_frame)
      f.push_back(to_json(a, sections));
    j["per_frame"] = f;
  }
  return j;
}

}  // namespace granular
