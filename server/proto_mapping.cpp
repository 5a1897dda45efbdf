#include "server/proto_mapping.hpp"

#include <google/protobuf/util/json_util.h>

#include <nlohmann/json.hpp>

#include "protocol/run_health.hpp"
#include "study/metric_row.hpp"

namespace granular::server {

namespace {

void set(v1::MeanStd* out, const db::MeanStd& m) {
  out->set_mean(m.mean);
  out->set_std(m.std);
}

db::MeanStd get(const v1::MeanStd& m) {
  return {m.mean(), m.std()};
}

v1::Study::ShapeCase shape_case(const std::string& text) {
  if (text == "A") return v1::Study::A;
  if (text == "B") return v1::Study::B;
  if (text == "CUSTOM") return v1::Study::CUSTOM;
  return v1::Study::SHAPE_CASE_UNSPECIFIED;
}

}  // namespace

v1::RunState to_proto(db::RunState state) {
  switch (state) {
    case db::RunState::Queued:
      return v1::RUN_STATE_QUEUED;
    case db::RunState::Running:
      return v1::RUN_STATE_RUNNING;
    case db::RunState::Succeeded:
      return v1::RUN_STATE_SUCCEEDED;
    case db::RunState::Failed:
      return v1::RUN_STATE_FAILED;
    case db::RunState::Cancelled:
      return v1::RUN_STATE_CANCELLED;
  }
  return v1::RUN_STATE_UNSPECIFIED;
}

v1::RunCounts to_proto(const db::RunCounts& c) {
  v1::RunCounts out;
  out.set_queued(int(c.queued));
  out.set_running(int(c.running));
  out.set_succeeded(int(c.succeeded));
  out.set_failed(int(c.failed));
  out.set_cancelled(int(c.cancelled));
  return out;
}

v1::StudyRecord to_proto(const db::StudySummary& s, const std::string& study_json) {
  v1::StudyRecord out;
  out.set_id(s.id);
  out.set_request_id(s.request_id);
  if (!study_json.empty()) {
    google::protobuf::util::JsonParseOptions options;
    options.ignore_unknown_fields = true;
    (void)google::protobuf::util::JsonStringToMessage(study_json, out.mutable_study(), options);
  }
  out.set_state(to_proto(s.state));
  *out.mutable_counts() = to_proto(s.runs);
  out.set_cancel_requested(s.cancel_requested);
  out.set_create_time_ms(s.created_at);
  return out;
}

v1::RunRecord to_proto(const db::RunRecord& r, double target_strain) {
  v1::RunRecord out;
  out.set_id(r.id);
  out.set_study_id(r.study_id);
  out.set_name(r.name);
  out.set_size_span(r.size_span);
  out.set_seed(r.seed);
  out.set_params_hash(r.params_hash);
  out.set_state(to_proto(r.state));
  out.set_attempts(r.attempts);
  out.set_max_attempts(r.max_attempts);
  out.set_progress_strain(r.progress_strain);
  out.set_last_error(r.last_error.value_or(""));
  out.set_reused_from(r.reused_from.value_or(""));
  if (r.state == db::RunState::Running) out.set_lease_owner(r.lease_owner.value_or(""));
  out.set_create_time_ms(r.created_at);
  out.set_start_time_ms(r.started_at.value_or(0));
  out.set_finish_time_ms(r.finished_at.value_or(0));
  out.set_target_strain(target_strain);
  return out;
}

v1::MetricRow to_proto(const db::MetricRow& row) {
  return to_metric_row(row);
}

db::MetricRow from_proto(const v1::MetricRow& row) {
  return from_metric_row<db::MetricRow>(row);
}

v1::RunResult to_proto(const db::StudyResultRow& row) {
  v1::RunResult out;
  out.set_run_id(row.run_id);
  out.set_name(row.name);
  out.set_shape_case(shape_case(row.shape_case));
  out.set_size_span(row.size_span);
  out.set_seed(row.seed);
  out.set_reused_from(row.reused_from.value_or(""));
  if (!row.result) return out;
  const db::RunResult& r = *row.result;
  out.set_from_strain(r.from_strain);
  out.set_rows(r.rows);
  set(out.mutable_solid_fraction(), r.solid_fraction);
  set(out.mutable_q_over_p(), r.q_over_p);
  set(out.mutable_p(), r.p);
  set(out.mutable_coordination(), r.coordination);
  set(out.mutable_floating_fraction(), r.floating_fraction);
  out.set_details_json(r.result_json);
  const auto details = nlohmann::json::parse(r.result_json, nullptr, false);
  if (details.is_object() && details.contains("compression")) {
    const auto& c = details["compression"];
    out.set_compression_steps(c.value("steps", std::int64_t(0)));
    out.set_compression_reached(c.value("reached", false));
    out.set_compression_solid_fraction(c.value("solid_fraction", 0.0));
    out.set_compression_sxx_over_syy(c.value("sxx_over_syy", 0.0));
  }
  // The solve's own checks over the steady window, from the worker's report (absent from
  // results stored before the report carried them: left at zero).
  if (details.is_object() && details.contains("steady_state") &&
      details["steady_state"].is_object()) {
    const auto& st = details["steady_state"];
    const auto mean_std = [&](const char* key, v1::MeanStd* into) {
      if (!st.contains(key) || !st[key].is_object()) return;
      const auto number = [&](const char* field) {
        const auto it = st[key].find(field);
        return it != st[key].end() && it->is_number() ? it->get<double>() : 0.0;
      };
      into->set_mean(number("mean"));
      into->set_std(number("std"));
    };
    mean_std("balance_yy", out.mutable_balance_yy());
    mean_std("balance_xy", out.mutable_balance_xy());
    mean_std("unbalanced_mean", out.mutable_unbalanced_mean());
    mean_std("unbalanced_max", out.mutable_unbalanced_max());
    if (st.contains("capped_fraction") && st["capped_fraction"].is_number())
      out.set_capped_fraction(st["capped_fraction"].get<double>());
  }
  // Run health's warnings, from the worker's report (a stored result carries no failure: a
  // failed run has no result).
  if (details.is_object() && details.contains("health") && details["health"].is_object()) {
    const auto& issues = details["health"].value("issues", nlohmann::json::array());
    for (const auto& i : issues) {
      if (!i.is_object() || i.value("fatal", false)) continue;
      HealthIssue issue;
      issue.check = i.value("check", std::string());
      issue.message = i.value("message", std::string());
      issue.rows = i.value("rows", 1);
      out.add_warnings(describe(issue));
    }
  }
  return out;
}

db::RunResult from_proto(const v1::RunResult& r) {
  db::RunResult out;
  out.solid_fraction = get(r.solid_fraction());
  out.q_over_p = get(r.q_over_p());
  out.p = get(r.p());
  out.coordination = get(r.coordination());
  out.floating_fraction = get(r.floating_fraction());
  out.from_strain = r.from_strain();
  out.rows = r.rows();
  out.result_json = r.details_json();
  return out;
}

}  // namespace granular::server
