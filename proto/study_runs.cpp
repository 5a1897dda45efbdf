#include "proto/study_runs.hpp"

#include <array>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "proto/sha256.hpp"
#include "proto/study_validation.hpp"

namespace granular {
namespace {

using granular::v1::Study;

ShapeCase shape_case_of(Study::ShapeCase c) {
  switch (c) {
    case Study::A:
      return ShapeCase::A;
    case Study::B:
      return ShapeCase::B;
    case Study::CUSTOM:
      return ShapeCase::Custom;
    default:
      break;
  }
  throw StudyError("case",
                   "case must be A, B or CUSTOM (got " + std::to_string(static_cast<int>(c)) + ")");
}

void append_double(std::string& out, double v) {
  if (v == 0.0) v = 0.0;  // -0 -> 0
  std::array<char, 64> buf{};
  const auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  if (ec != std::errc()) throw std::logic_error("canonical_run_text: to_chars failed");
  out.append(buf.data(), end);
}

void line(std::string& out, std::string_view key, double v) {
  out += key;
  out += '=';
  append_double(out, v);
  out += '\n';
}

void line(std::string& out, std::string_view key, std::uint64_t v) {
  out += key;
  out += '=';
  out += std::to_string(v);
  out += '\n';
}

void line(std::string& out, std::string_view key, int v) {
  out += key;
  out += '=';
  out += std::to_string(v);
  out += '\n';
}

}  // namespace

Study with_defaults(const Study& study) {
  const RunParams d{};
  Study s = study;
  if (!s.has_lambda_min()) s.set_lambda_min(d.lambda_min);
  if (!s.has_lambda_max()) s.set_lambda_max(d.lambda_max);
  if (!s.has_particles()) s.set_particles(d.particles);
  if (!s.has_friction()) s.set_friction(d.friction);
  if (!s.has_wall_friction()) s.set_wall_friction(d.wall_friction);
  if (!s.has_inertial_number()) s.set_inertial_number(d.inertial_number);
  if (!s.has_pressure()) s.set_pressure(d.pressure);
  if (!s.has_target_strain()) s.set_target_strain(d.target_strain);
  if (s.seeds().empty()) s.add_seeds(d.seed);
  auto* solver = s.mutable_solver();
  if (!solver->has_time_step()) solver->set_time_step(d.time_step);
  if (!solver->has_tolerance()) solver->set_tolerance(d.tolerance);
  if (!solver->has_max_iterations()) solver->set_max_iterations(d.max_iterations);
  if (!solver->has_theta()) solver->set_theta(d.theta);
  auto* output = s.mutable_output();
  if (!output->has_output_every_strain()) output->set_output_every_strain(d.output_every_strain);
  if (!output->has_checkpoint_every_strain()) {
    output->set_checkpoint_every_strain(d.checkpoint_every_strain);
  }
  return s;
}

std::vector<RunParams> expand_runs(const Study& study) {
  validate_study(study);
  const Study s = with_defaults(study);

  RunParams base;
  base.shape_case = shape_case_of(s.case_());
  base.lambda_min = s.lambda_min();
  base.lambda_max = s.lambda_max();
  base.custom_lambda.reserve(static_cast<std::size_t>(s.custom_lambda_size()));
  for (const auto& point : s.custom_lambda())
    base.custom_lambda.emplace_back(point.u(), point.lambda());
  base.particles = s.particles();
  base.friction = s.friction();
  base.wall_friction = s.wall_friction();
  base.inertial_number = s.inertial_number();
  base.pressure = s.pressure();
  base.target_strain = s.target_strain();
  base.time_step = s.solver().time_step();
  base.tolerance = s.solver().tolerance();
  base.max_iterations = s.solver().max_iterations();
  base.theta = s.solver().theta();
  base.output_every_strain = s.output().output_every_strain();
  base.checkpoint_every_strain = s.output().checkpoint_every_strain();

  std::vector<RunParams> runs;
  runs.reserve(static_cast<std::size_t>(s.size_spans_size()) *
               static_cast<std::size_t>(s.seeds_size()));
  for (const double span : s.size_spans()) {
    for (const std::uint64_t seed : s.seeds()) {
      RunParams run = base;
      run.size_span = span;
      run.seed = seed;
      runs.push_back(std::move(run));
    }
  }
  return runs;
}

std::string canonical_run_text(const RunParams& run) {
  // One name per field of RunParams: this stops compiling when a field is added or removed,
  // so that the canonical text (and its format line) is updated with it.
  const auto& [shape_case, size_span, lambda_min, lambda_max, custom_lambda, particles, seed,
               friction, wall_friction, inertial_number, pressure, target_strain, time_step,
               tolerance, max_iterations, theta, output_every_strain, checkpoint_every_strain] =
      run;

  std::string out = "granular-run/1\n";
  out += "shape_case=";
  out += to_string(shape_case);
  out += '\n';
  line(out, "size_span", size_span);
  line(out, "lambda_min", lambda_min);
  line(out, "lambda_max", lambda_max);
  out += "custom_lambda=";
  for (std::size_t i = 0; i < custom_lambda.size(); ++i) {
    if (i > 0) out += ',';
    append_double(out, custom_lambda[i].first);
    out += ':';
    append_double(out, custom_lambda[i].second);
  }
  out += '\n';
  line(out, "particles", particles);
  line(out, "seed", seed);
  line(out, "friction", friction);
  line(out, "wall_friction", wall_friction);
  line(out, "inertial_number", inertial_number);
  line(out, "pressure", pressure);
  line(out, "target_strain", target_strain);
  line(out, "time_step", time_step);
  line(out, "tolerance", tolerance);
  line(out, "max_iterations", max_iterations);
  line(out, "theta", theta);
  line(out, "output_every_strain", output_every_strain);
  line(out, "checkpoint_every_strain", checkpoint_every_strain);
  return out;
}

std::string canonical_run_hash(const RunParams& run) {
  return sha256_hex(canonical_run_text(run));
}

std::string run_name(const RunParams& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%s-S%.3f-seed%llu", to_string(p.shape_case), p.size_span,
                static_cast<unsigned long long>(p.seed));
  return buf;
}

}  // namespace granular
