#include "client/report_analysis.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "client/rpc_error.hpp"

namespace granular::client {

namespace v1 = granular::v1;
using nlohmann::json;

namespace {

// A steady window of more frames is sampled at this many, evenly.
constexpr int kReportWindowFrames = 50;

double number(const json& j, const std::string& what) {
  if (j.is_null()) return std::numeric_limits<double>::quiet_NaN();
  if (!j.is_number())
    throw std::invalid_argument("the window's analysis: " + what + " is not a number");
  return j.get<double>();
}

const json& member(const json& j, const std::string& name, const std::string& where) {
  if (!j.is_object() || !j.contains(name))
    throw std::invalid_argument("the window's analysis has no " + where + name);
  return j.at(name);
}

report::MeanStd scalar(const json& window, const std::string& name) {
  const json& s = member(member(window, "scalars", ""), name, "scalar ");
  return {number(member(s, "mean", name + "."), name + ".mean"),
          number(member(s, "std", name + "."), name + ".std")};
}

report::PolarSteady polar(const json& window, const char* values, const char* fit) {
  report::PolarSteady p;
  const json& v = member(member(window, "distributions", ""), values, "distributions.");
  if (!v.is_array())
    throw std::invalid_argument(std::string("distributions.") + values + " is not a list");
  for (const json& x : v)
    p.values.push_back(number(x, std::string("distributions.") + values));
  const json& f =
      member(member(member(window, "fabric", ""), "moments", "fabric."), fit, "fabric.moments.");
  p.mean = number(member(f, "mean", fit), std::string(fit) + ".mean");
  p.a = number(member(f, "a", fit), std::string(fit) + ".a");
  p.theta = number(member(f, "theta", fit), std::string(fit) + ".theta");
  return p;
}

}  // namespace

report::RunMicro micro_from_window_json(const report::RunKey& key, const json& w) {
  report::RunMicro m;
  static_cast<report::RunKey&>(m) = key;
  m.q_over_p = scalar(w, "q_over_p");
  m.q_over_p_sum = scalar(w, "q_over_p_sum");
  m.q_over_p_root = scalar(w, "q_over_p_root");
  m.a_branch = scalar(w, "moments.a_B");
  m.a_radial = scalar(w, "moments.a_fn");
  m.a_orthoradial = scalar(w, "moments.a_ft");
  m.a_length = scalar(w, "moments.a_l");
  m.theta_branch = scalar(w, "moments.theta_B");
  m.theta_radial = scalar(w, "moments.theta_fn");
  m.theta_orthoradial = scalar(w, "moments.theta_ft");
  m.theta_length = scalar(w, "moments.theta_l");
  m.orientation = scalar(w, "orientation.mean_angle");
  const json& classes = member(w, "classes", "");
  if (!classes.is_array())
    throw std::invalid_argument("the window's analysis: classes is not a list");
  for (std::size_t k = 0; k < classes.size(); ++k) {
    const std::string n = "class." + std::to_string(k) + ".";
    report::ClassSteady c;
    c.lambda_low = number(member(classes[k], "lambda_low", n), n + "lambda_low");
    c.lambda_high = number(member(classes[k], "lambda_high", n), n + "lambda_high");
    c.coordination = scalar(w, n + "coordination");
    c.floating_fraction = scalar(w, n + "floating_fraction");
    c.q_over_p = scalar(w, n + "q_over_p");
    m.classes.push_back(c);
  }
  m.branch = polar(w, "probability", "branch");
  m.radial_force = polar(w, "radial_force", "radial_force");
  m.orthoradial_force = polar(w, "orthoradial_force", "orthoradial_force");
  m.length = polar(w, "length", "length");
  return m;
}

report::RunMicro fetch_run_micro(Connection& connection, const report::RunKey& key,
                                 double from_strain, bool orientation_history) {
  v1::QueryFrameRequest request;
  request.set_run_id(key.run_id);
  request.set_from_strain(from_strain);
  request.set_bins(36);
  request.set_class_width(1.0);
  request.set_max_frames(kReportWindowFrames);
  v1::QueryFrameResponse window;
  {
    grpc::ClientContext context;
    connection.prepare_unary(context);
    check(connection.stub().QueryFrame(&context, request, &window));
  }
  const json parsed = json::parse(window.analysis_json(), nullptr, false);
  if (parsed.is_discarded())
    throw std::invalid_argument("the server's analysis of run " + key.run_id +
                                " is not valid JSON");
  report::RunMicro m = micro_from_window_json(key, parsed);
  // The orientation at every archived frame: the shear's frames (the compressed sample's is at
  // strain 0).
  for (int k = 0; orientation_history && k < window.frame_count(); ++k) {
    v1::QueryFrameRequest one;
    one.set_run_id(key.run_id);
    one.mutable_frame()->set_index(k);
    one.set_what("orientation");
    v1::QueryFrameResponse frame;
    grpc::ClientContext context;
    connection.prepare_unary(context);
    check(connection.stub().QueryFrame(&context, one, &frame));
    const json j = json::parse(frame.analysis_json(), nullptr, false);
    if (j.is_discarded() || !j.contains("orientation"))
      throw std::invalid_argument("the server's orientation of run " + key.run_id + ", frame " +
                                  std::to_string(k) + " cannot be read");
    const double angle =
        number(member(j.at("orientation"), "mean_angle", "orientation."), "orientation.mean_angle");
    if (std::isfinite(angle)) m.orientation_history.push_back({frame.strain(), angle});
  }
  return m;
}

}  // namespace granular::client
