#include "worker/run_report.hpp"

namespace granular {

namespace {

nlohmann::json mean_std_json(const MeanStd& m) {
  return {{"mean", m.mean}, {"std", m.std}};
}

void set(v1::MeanStd* out, const MeanStd& m) {
  out->set_mean(m.mean);
  out->set_std(m.std);
}

}  // namespace

nlohmann::json health_json(const RunHealth& h) {
  nlohmann::json issues = nlohmann::json::array();
  for (const HealthIssue& i : h.issues())
    issues.push_back({{"check", i.check},
                      {"fatal", i.fatal},
                      {"strain", i.strain},
                      {"rows", i.rows},
                      {"message", i.message}});
  return {{"status", h.status()}, {"issues", issues}};
}

nlohmann::json run_summary(const RunParams& p, const std::string& hash, const SimpleShear& run) {
  const SteadyState s = run.steady_state();
  const CompressionReport& c = run.compression();
  return {{"case", to_string(p.shape_case)},
          {"size_span", p.size_span},
          {"seed", p.seed},
          {"params_hash", hash},
          {"compression",
           {{"reached", c.reached},
            {"steps", c.steps},
            {"solid_fraction", c.solid_fraction},
            {"p", c.p},
            {"sxx_over_syy", c.sxx_over_syy},
            {"period", c.period},
            {"height", c.height}}},
          {"shear",
           {{"initial_height", run.initial_height()},
            {"shear_rate", run.shear_rate()},
            {"wall_velocity", run.wall_velocity()},
            {"steps", run.shear_steps_total()},
            {"steps_not_converged", run.world().stats().steps_not_converged},
            {"unglued", run.unglued()}}},
          {"health", health_json(run.health())},
          {"steady_state",
           {{"from_strain", s.from_strain},
            {"rows", s.rows},
            {"solid_fraction", mean_std_json(s.solid_fraction)},
            {"q_over_p", mean_std_json(s.q_over_p)},
            {"p", mean_std_json(s.p)},
            {"coordination", mean_std_json(s.coordination)},
            {"floating_fraction", mean_std_json(s.floating_fraction)},
            {"balance_yy", mean_std_json(s.balance_yy)},
            {"balance_xy", mean_std_json(s.balance_xy)},
            {"unbalanced_mean", mean_std_json(s.unbalanced_mean)},
            {"unbalanced_max", mean_std_json(s.unbalanced_max)},
            {"capped_fraction", s.capped_fraction}}}};
}

v1::RunResult to_run_result(const RunParams& p, const SimpleShear& run,
                            const nlohmann::json& details) {
  const SteadyState s = run.steady_state();
  const CompressionReport& c = run.compression();
  v1::RunResult out;
  out.set_shape_case(p.shape_case == ShapeCase::A   ? v1::Study::A
                     : p.shape_case == ShapeCase::B ? v1::Study::B
                                                    : v1::Study::CUSTOM);
  out.set_size_span(p.size_span);
  out.set_seed(p.seed);
  out.set_from_strain(s.from_strain);
  out.set_rows(s.rows);
  set(out.mutable_solid_fraction(), s.solid_fraction);
  set(out.mutable_q_over_p(), s.q_over_p);
  set(out.mutable_p(), s.p);
  set(out.mutable_coordination(), s.coordination);
  set(out.mutable_floating_fraction(), s.floating_fraction);
  set(out.mutable_balance_yy(), s.balance_yy);
  set(out.mutable_balance_xy(), s.balance_xy);
  set(out.mutable_unbalanced_mean(), s.unbalanced_mean);
  set(out.mutable_unbalanced_max(), s.unbalanced_max);
  out.set_capped_fraction(s.capped_fraction);
  out.set_compression_steps(c.steps);
  out.set_compression_reached(c.reached);
  out.set_compression_solid_fraction(c.solid_fraction);
  out.set_compression_sxx_over_syy(c.sxx_over_syy);
  for (const HealthIssue& i : run.health().issues())
    if (!i.fatal) out.add_warnings(describe(i));
  out.set_details_json(details.dump());
  return out;
}

}  // namespace granular
