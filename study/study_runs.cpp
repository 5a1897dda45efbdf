#include "study/study_runs.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "protocol/scaled_samples.hpp"
#include "study/sha256.hpp"
#include "study/study_validation.hpp"

namespace granular {
namespace {

using granular::v1::Study;

// The first line of the canonical text; a new format changes it (and every hash).
constexpr std::string_view kFormat = "granular-run/2";  // 2: solver_method added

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
  if (!solver->has_method()) solver->set_method(to_string(d.solver_method));
  if (s.has_scaling() && !s.scaling().has_cut()) s.mutable_scaling()->set_cut(kDefaultScalingCut);
  auto* output = s.mutable_output();
  if (!output->has_output_every_strain()) output->set_output_every_strain(d.output_every_strain);
  if (!output->has_checkpoint_every_strain()) {
    output->set_checkpoint_every_strain(d.checkpoint_every_strain);
  }
  return s;
}

std::vector<StudyRun> expand_study(const Study& study) {
  validate_study(study);
  const Study s = with_defaults(study);

  RunParams base;
  base.shape_case = shape_case_of(s.case_());
  base.lambda_min = s.lambda_min();
  base.lambda_max = s.lambda_max();
  base.custom_lambda.reserve(static_cast<std::size_t>(s.custom_lambda_size()));
  for (const auto& point : s.custom_lambda())
    base.custom_lambda.emplace_back(point.u(), point.lambda());
  base.psd.reserve(static_cast<std::size_t>(s.psd_size()));
  for (const auto& point : s.psd())
    base.psd.emplace_back(point.u(), point.passing());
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
  base.solver_method =
      s.solver().method() == "anderson" ? ContactSolver::Anderson : ContactSolver::Nlgs;
  base.output_every_strain = s.output().output_every_strain();
  base.checkpoint_every_strain = s.output().checkpoint_every_strain();

  const bool scaling = s.has_scaling();
  const double cut = s.scaling().has_cut() ? s.scaling().cut() : kDefaultScalingCut;
  std::vector<StudyRun> runs;
  runs.reserve(static_cast<std::size_t>(s.size_spans_size()) *
               static_cast<std::size_t>(s.seeds_size()) * (scaling ? 1 + kScaledSamples : 1));
  for (const double span : s.size_spans()) {
    // The scaled samples of the span's prototypes differ in their seed only: made once per span
    // (each takes some hundred microseconds of the grading's tables; a study may have 16 000
    // seeds).
    std::vector<ScaledSample> scaled_of_span;
    for (const std::uint64_t seed : s.seeds()) {
      RunParams run = base;
      // -0 is the size span 0 (the canonical text writes both as 0; so do the run names).
      run.size_span = span == 0.0 ? 0.0 : span;
      run.seed = seed;
      // At S = 0 case B draws case A's sample, grain for grain: the run is case A's, so it
      // hashes as that run and is computed once for both cases.
      run.shape_case = drawn_shape_case(run.shape_case, run.size_span);
      // At S = 0 every grain has one size and the grading does not matter (protocol/sample.hpp):
      // the run is the run without it.
      if (run.size_span == 0.0) run.psd.clear();
      // The table (0, 0), (1, 1) is the uniform grading: the same sample as no table, so the
      // same run (one hash, computed once).
      if (run.psd == std::vector<std::pair<double, double>>{{0.0, 0.0}, {1.0, 1.0}})
        run.psd.clear();
      runs.push_back({run, run_name(run)});
      if (!scaling) continue;
      const std::string prototype = runs.back().name;
      // validate_study checked that scaled_samples takes every prototype of the study.
      if (scaled_of_span.empty()) scaled_of_span = scaled_samples(run, cut);
      for (const ScaledSample& scaled : scaled_of_span) {
        RunParams params = scaled.params;
        params.seed = seed;
        runs.push_back({std::move(params), prototype + "-" + scaled.key()});
      }
    }
  }
  return runs;
}

std::size_t study_run_count(const Study& study) {
  return static_cast<std::size_t>(study.size_spans_size()) *
         static_cast<std::size_t>(std::max(study.seeds_size(), 1)) *
         (study.has_scaling() ? 1 + kScaledSamples : 1);
}

std::vector<RunParams> expand_runs(const Study& study) {
  std::vector<StudyRun> named = expand_study(study);
  std::vector<RunParams> runs;
  runs.reserve(named.size());
  for (StudyRun& r : named)
    runs.push_back(std::move(r.params));
  return runs;
}

std::string canonical_run_text(const RunParams& run) {
  // One name per field of RunParams: this stops compiling when a field is added or removed,
  // so that the canonical text (and its format line) is updated with it.
  const auto& [shape_case, size_span, lambda_min, lambda_max, custom_lambda, psd, particles, seed,
               friction, wall_friction, inertial_number, pressure, target_strain, time_step,
               tolerance, max_iterations, theta, solver_method, output_every_strain,
               checkpoint_every_strain] = run;

  std::string out(kFormat);
  out += '\n';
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
  // Only a custom grading has this line, so the texts (and hashes) of the runs drawn uniformly
  // by area are those they had before gradings could be given.
  if (!psd.empty()) {
    out += "psd=";
    for (std::size_t i = 0; i < psd.size(); ++i) {
      if (i > 0) out += ',';
      append_double(out, psd[i].first);
      out += ':';
      append_double(out, psd[i].second);
    }
    out += '\n';
  }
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
  out += "solver_method=";
  out += to_string(solver_method);
  out += '\n';
  line(out, "output_every_strain", output_every_strain);
  line(out, "checkpoint_every_strain", checkpoint_every_strain);
  return out;
}

namespace {

// Reads canonical_run_text back, line by line in its fixed order.
class CanonicalReader {
 public:
  explicit CanonicalReader(std::string_view text) : rest_(text) {}

  void expect_format() {
    const std::string_view l = next_line();
    if (l != kFormat)
      bad("the format line is \"" + std::string(l) + "\", not \"" + std::string(kFormat) + "\"");
  }
  // Whether the next line is KEY=... (an optional line).
  bool next_is(std::string_view key) const {
    return rest_.size() > key.size() && rest_.substr(0, key.size()) == key &&
           rest_[key.size()] == '=';
  }
  std::string_view value(std::string_view key) {
    const std::string_view l = next_line();
    if (l.size() <= key.size() || l.substr(0, key.size()) != key || l[key.size()] != '=')
      bad("line " + std::to_string(line_) + " is \"" + std::string(l) + "\", expected " +
          std::string(key) + "=...");
    return l.substr(key.size() + 1);
  }
  double real(std::string_view key) { return to_double(key, value(key)); }
  template <class Int>
  Int integer(std::string_view key) {
    const std::string_view v = value(key);
    Int x{};
    const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
    if (ec != std::errc() || end != v.data() + v.size())
      bad(std::string(key) + " \"" + std::string(v) + "\" is not an integer");
    return x;
  }
  double to_double(std::string_view key, std::string_view v) {
    if (v == "nan") return std::numeric_limits<double>::quiet_NaN();
    if (v == "inf") return std::numeric_limits<double>::infinity();
    if (v == "-inf") return -std::numeric_limits<double>::infinity();
    double x = 0.0;
    const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
    if (ec != std::errc() || end != v.data() + v.size())
      bad(std::string(key) + " \"" + std::string(v) + "\" is not a number");
    return x;
  }
  void expect_end() {
    if (!rest_.empty())
      bad("text after the last field: \"" + std::string(rest_.substr(0, 40)) + "\"");
  }
  [[noreturn]] void bad(const std::string& what) const {
    throw std::invalid_argument("canonical run text: " + what);
  }

 private:
  std::string_view next_line() {
    const std::size_t nl = rest_.find('\n');
    if (nl == std::string_view::npos)
      bad("ends at line " + std::to_string(line_ + 1) + " without a newline");
    const std::string_view l = rest_.substr(0, nl);
    rest_.remove_prefix(nl + 1);
    ++line_;
    return l;
  }
  std::string_view rest_;
  int line_ = 0;
};

// A table line KEY=a:b,c:d,... (empty allowed).
std::vector<std::pair<double, double>> read_pairs(CanonicalReader& in, std::string_view key,
                                                  std::string_view form) {
  std::vector<std::pair<double, double>> out;
  std::string_view table = in.value(key);
  const std::string k(key);
  while (!table.empty()) {
    const std::size_t comma = table.find(',');
    const std::string_view pair = table.substr(0, comma);
    const std::size_t colon = pair.find(':');
    if (colon == std::string_view::npos)
      in.bad(k + " entry \"" + std::string(pair) + "\" is not " + std::string(form));
    out.emplace_back(in.to_double(k + " first", pair.substr(0, colon)),
                     in.to_double(k + " second", pair.substr(colon + 1)));
    if (comma == std::string_view::npos) break;
    table.remove_prefix(comma + 1);
    if (table.empty()) in.bad(k + " ends with a comma");
  }
  return out;
}

}  // namespace

RunParams parse_canonical_run_text(std::string_view text) {
  CanonicalReader in(text);
  in.expect_format();
  RunParams p;
  const std::string_view c = in.value("shape_case");
  if (c == "A")
    p.shape_case = ShapeCase::A;
  else if (c == "B")
    p.shape_case = ShapeCase::B;
  else if (c == "CUSTOM")
    p.shape_case = ShapeCase::Custom;
  else
    in.bad("shape_case \"" + std::string(c) + "\" is not A, B or CUSTOM");
  p.size_span = in.real("size_span");
  p.lambda_min = in.real("lambda_min");
  p.lambda_max = in.real("lambda_max");
  p.custom_lambda = read_pairs(in, "custom_lambda", "u:lambda");
  if (in.next_is("psd")) {
    p.psd = read_pairs(in, "psd", "u:passing");
    if (p.psd.empty()) in.bad("psd is empty (the line is written only for a grading)");
  }
  p.particles = in.integer<int>("particles");
  p.seed = in.integer<std::uint64_t>("seed");
  p.friction = in.real("friction");
  p.wall_friction = in.real("wall_friction");
  p.inertial_number = in.real("inertial_number");
  p.pressure = in.real("pressure");
  p.target_strain = in.real("target_strain");
  p.time_step = in.real("time_step");
  p.tolerance = in.real("tolerance");
  p.max_iterations = in.integer<int>("max_iterations");
  p.theta = in.real("theta");
  const std::string_view method = in.value("solver_method");
  if (method == "nlgs")
    p.solver_method = ContactSolver::Nlgs;
  else if (method == "anderson")
    p.solver_method = ContactSolver::Anderson;
  else
    in.bad("solver_method \"" + std::string(method) + "\" is not nlgs or anderson");
  p.output_every_strain = in.real("output_every_strain");
  p.checkpoint_every_strain = in.real("checkpoint_every_strain");
  in.expect_end();
  // Anything the writer would not have written (a "+1", "1.0", "-0", leading zeros) reads as a
  // number but is not this text: the hash of the text would then name other parameters.
  if (canonical_run_text(p) != text) in.bad("not in canonical form (it reads back as other text)");
  return p;
}

RunParams canonical_run_params(std::string_view text, std::string_view params_hash) {
  const std::string hash = sha256_hex(text);
  if (hash != params_hash)
    throw std::invalid_argument("canonical run text: its SHA-256 is " + hash + ", not the run's " +
                                "params hash " + std::string(params_hash));
  return parse_canonical_run_text(text);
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
