#include "study/study_validation.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <system_error>

#include "protocol/run_params.hpp"
#include "protocol/sample.hpp"
#include "protocol/scaled_samples.hpp"
#include "study/study_runs.hpp"

namespace granular {
namespace {

// Shortest text that reads back as the same double ("1.2", "1e-05", "nan", "inf").
std::string show(double v) {
  std::array<char, 64> buf{};
  const auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  if (ec != std::errc()) return "?";
  return std::string(buf.data(), end);
}

std::string show(std::int64_t v) {
  return std::to_string(v);
}

std::string indexed(std::string_view name, int i) {
  return std::string(name) + "[" + std::to_string(i) + "]";
}

[[noreturn]] void refuse(const std::string& field, const std::string& rule,
                         const std::string& got) {
  throw StudyError(field, field + " " + rule + " (got " + got + ")");
}

void require_finite(const std::string& field, double v) {
  if (!std::isfinite(v)) refuse(field, "must be a finite number", show(v));
}

// lo <= v <= hi
void require_in(const std::string& field, double v, double lo, double hi) {
  require_finite(field, v);
  if (!(v >= lo && v <= hi))
    refuse(field, "must be in [" + show(lo) + ", " + show(hi) + "]", show(v));
}

// lo < v <= hi
void require_in_left_open(const std::string& field, double v, double lo, double hi) {
  require_finite(field, v);
  if (!(v > lo && v <= hi))
    refuse(field, "must be in (" + show(lo) + ", " + show(hi) + "]", show(v));
}

void require_positive(const std::string& field, double v) {
  require_finite(field, v);
  if (!(v > 0.0)) refuse(field, "must be > 0", show(v));
}

void require_int_in(const std::string& field, std::int64_t v, std::int64_t lo, std::int64_t hi) {
  if (v < lo || v > hi) refuse(field, "must be in [" + show(lo) + ", " + show(hi) + "]", show(v));
}

// A number as a reader wants it in a sentence: 3 significant digits ("8", "1.37", "0.6").
std::string brief(double v) {
  std::array<char, 64> buf{};
  const auto [end, ec] =
      std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::general, 3);
  if (ec != std::errc()) return "?";
  return std::string(buf.data(), end);
}

// Refuses a particle count too small for the samples of some size span to hold their longest
// grains (protocol/sample.hpp, sample_scale): names the span that needs the most grains, the
// count it needs and the cell the given count would pack into. Called once every field it reads
// has been validated.
void require_representative(const granular::v1::Study& study, double lambda_min, double lambda_max,
                            int particles) {
  using granular::v1::Study;
  RunParams p;
  p.shape_case = shape_case_of(study.case_());
  p.lambda_min = lambda_min;
  p.lambda_max = lambda_max;
  for (const auto& point : study.custom_lambda())
    p.custom_lambda.emplace_back(point.u(), point.lambda());
  for (const auto& point : study.psd())
    p.psd.emplace_back(point.u(), point.passing());
  int worst = -1;
  SampleScale need;
  for (int i = 0; i < study.size_spans_size(); ++i) {
    p.size_span = study.size_spans(i);
    const SampleScale scale = sample_scale(p);
    if (worst < 0 || scale.min_particles > need.min_particles) {
      worst = i;
      need = scale;
    }
  }
  if (worst < 0 || particles >= need.min_particles) return;
  const std::string shapes = p.shape_case == ShapeCase::Custom
                                 ? "case CUSTOM"
                                 : std::string("case ") + to_string(p.shape_case) + ", lambda " +
                                       show(lambda_min) + " to " + show(lambda_max);
  // Rounded down, so that a count just short of the need never reads as meeting it.
  const double cell =
      std::floor(100.0 * std::sqrt(particles * need.mean_area / 0.8) / need.longest) / 100.0;
  refuse("particles",
         "must be at least " + std::to_string(need.min_particles) + " for size_spans[" +
             std::to_string(worst) + "] = " + show(study.size_spans(worst)) + " (" + shapes +
             "): its longest grain is " + brief(need.longest) + " mean sizes long, and " +
             std::to_string(particles) + " grains pack into a cell about " + brief(cell) +
             " longest grains wide and high, where " + brief(kMinCellInLongestGrains) +
             " are needed to represent the size span",
         std::to_string(particles));
}

// A scaling study (ScalingSettings in the .proto): its prototypes of case A or B with the
// uniform grading, every S above 0, a cut in (0.5, 1), and scaled samples that fit
// kMaxParticles (scaled_samples refuses them otherwise; its message names the count). Called
// once every other field has been validated.
void require_scalable(const granular::v1::Study& study, double lambda_min, double lambda_max,
                      int particles) {
  using granular::v1::Study;
  if (!study.has_scaling()) return;
  const double cut = study.scaling().has_cut() ? study.scaling().cut() : kDefaultScalingCut;
  require_finite("scaling.cut", cut);
  if (!(cut > 0.5 && cut < 1.0)) refuse("scaling.cut", "must be in (0.5, 1)", show(cut));
  if (study.case_() != Study::A && study.case_() != Study::B)
    refuse("case", "must be A or B in a scaling study (the prototype's correlation)",
           Study::ShapeCase_Name(study.case_()));
  const bool uniform =
      study.psd().empty() || (study.psd_size() == 2 && study.psd(0).u() == 0.0 &&
                              study.psd(0).passing() == 0.0 && study.psd(1).u() == 1.0 &&
                              study.psd(1).passing() == 1.0);  // the table of the uniform grading
  if (!uniform)
    refuse("psd", "must be empty in a scaling study (the prototype has the uniform grading)",
           std::to_string(study.psd_size()) + " points");
  for (int i = 0; i < study.size_spans_size(); ++i)
    if (!(study.size_spans(i) > 0.0))
      refuse(indexed("size_spans", i),
             "must be above 0 in a scaling study (one size has nothing to cut)",
             show(study.size_spans(i)));
  // At most kMaxScalingSpans spans: too many runs is the seeds' doing.
  const std::size_t runs = study_run_count(study);
  if (runs > kMaxRunsPerStudy)
    refuse("seeds",
           "make too many runs: size_spans x seeds x " + std::to_string(1 + kScaledSamples) +
               " must be at most " + std::to_string(kMaxRunsPerStudy) + " in a scaling study",
           std::to_string(runs) + " runs");
  RunParams p;
  p.shape_case = study.case_() == Study::A ? ShapeCase::A : ShapeCase::B;
  p.lambda_min = lambda_min;
  p.lambda_max = lambda_max;
  p.particles = particles;
  for (int i = 0; i < study.size_spans_size(); ++i) {
    p.size_span = study.size_spans(i);
    try {
      (void)scaled_samples(p, cut);
    } catch (const std::invalid_argument& e) {
      refuse("particles",
             "must leave every scaled sample of size_spans[" + std::to_string(i) +
                 "] = " + show(p.size_span) + " within the limits: " + e.what(),
             std::to_string(particles));
    }
  }
}

}  // namespace

void validate_study(const granular::v1::Study& study) {
  using granular::v1::Study;
  const RunParams d{};  // the defaults

  if (study.name().size() > kMaxNameBytes) {
    refuse("name", "must be at most " + std::to_string(kMaxNameBytes) + " bytes",
           std::to_string(study.name().size()) + " bytes");
  }
  if (study.description().size() > kMaxDescriptionBytes) {
    refuse("description", "must be at most " + std::to_string(kMaxDescriptionBytes) + " bytes",
           std::to_string(study.description().size()) + " bytes");
  }

  const Study::ShapeCase shape_case = study.case_();
  if (shape_case == Study::SHAPE_CASE_UNSPECIFIED) {
    refuse("case", "is required: A, B or CUSTOM", "none");
  }
  if (shape_case != Study::A && shape_case != Study::B && shape_case != Study::CUSTOM) {
    refuse("case", "must be A, B or CUSTOM", std::to_string(static_cast<int>(shape_case)));
  }

  if (study.size_spans().empty()) {
    refuse("size_spans", "is required: at least one size span S in [0, " + show(kMaxSizeSpan) + "]",
           "none");
  }
  if (static_cast<std::size_t>(study.size_spans_size()) > kMaxRunsPerStudy) {
    refuse("size_spans",
           "must have at most " + std::to_string(kMaxRunsPerStudy) + " entries (runs per study)",
           std::to_string(study.size_spans_size()));
  }
  std::map<double, int> first_span;  // -0 and 0 are the same key
  for (int i = 0; i < study.size_spans_size(); ++i) {
    const double s = study.size_spans(i);
    require_in(indexed("size_spans", i), s, 0.0, kMaxSizeSpan);
    const auto [at, fresh] = first_span.emplace(s, i);
    if (!fresh) {
      refuse(indexed("size_spans", i), "repeats size_spans[" + std::to_string(at->second) + "]",
             show(s));
    }
  }

  if (study.has_scaling()) {
    // Each span of a scaling study costs its scaled samples' tables (about 1 ms), and the
    // report pairs the runs by name, which holds S to 3 decimals (run_name).
    if (static_cast<std::size_t>(study.size_spans_size()) > kMaxScalingSpans)
      refuse(
          "size_spans",
          "must have at most " + std::to_string(kMaxScalingSpans) + " entries in a scaling study",
          std::to_string(study.size_spans_size()));
    std::map<std::string, int> first_name;
    RunParams named;  // the case and seed do not tell the names apart: the span alone does
    for (int i = 0; i < study.size_spans_size(); ++i) {
      named.size_span = study.size_spans(i);
      const std::string name = run_name(named);
      const auto [at, fresh] = first_name.emplace(name, i);
      if (!fresh)
        refuse(indexed("size_spans", i),
               "must differ from size_spans[" + std::to_string(at->second) +
                   "] in its first 3 decimals in a scaling study (its runs are named by S to 3 "
                   "decimals: " +
                   name + ")",
               show(study.size_spans(i)));
    }
  }

  const double lambda_min = study.has_lambda_min() ? study.lambda_min() : d.lambda_min;
  const double lambda_max = study.has_lambda_max() ? study.lambda_max() : d.lambda_max;
  require_in("lambda_min", lambda_min, 1.0, kMaxLambda);
  require_finite("lambda_max", lambda_max);
  if (!(lambda_max >= lambda_min && lambda_max <= kMaxLambda)) {
    refuse("lambda_max",
           "must be in [lambda_min, " + show(kMaxLambda) + "] = [" + show(lambda_min) + ", " +
               show(kMaxLambda) + "]",
           show(lambda_max));
  }

  const auto& table = study.custom_lambda();
  if (shape_case == Study::CUSTOM) {
    if (table.empty()) refuse("custom_lambda", "is required for case CUSTOM", "none");
    if (static_cast<std::size_t>(table.size()) > kMaxCustomLambdaPoints) {
      refuse("custom_lambda",
             "must have at most " + std::to_string(kMaxCustomLambdaPoints) + " points",
             std::to_string(table.size()));
    }
    for (int i = 0; i < table.size(); ++i) {
      const std::string at = indexed("custom_lambda", i);
      if (!table[i].has_u()) refuse(at + ".u", "is required", "none");
      if (!table[i].has_lambda()) refuse(at + ".lambda", "is required", "none");
      const double u = table[i].u();
      require_in(at + ".u", u, 0.0, 1.0);
      if (i > 0 && !(u > table[i - 1].u())) {
        refuse(at + ".u",
               "must be greater than custom_lambda[" + std::to_string(i - 1) +
                   "].u = " + show(table[i - 1].u()),
               show(u));
      }
      require_in(at + ".lambda", table[i].lambda(), 1.0, kMaxLambda);
    }
  } else if (!table.empty()) {
    refuse("custom_lambda",
           "is only for case CUSTOM (case is " + Study::ShapeCase_Name(shape_case) + ")",
           std::to_string(table.size()) + (table.size() == 1 ? " point" : " points"));
  }

  const auto& psd = study.psd();
  if (!psd.empty()) {
    if (psd.size() < 2)
      refuse("psd", "needs at least 2 points, (0, 0) and (1, 1), or none", "1 point");
    if (static_cast<std::size_t>(psd.size()) > kMaxPsdPoints)
      refuse("psd", "must have at most " + std::to_string(kMaxPsdPoints) + " points",
             std::to_string(psd.size()));
    for (int i = 0; i < psd.size(); ++i) {
      const std::string at = indexed("psd", i);
      if (!psd[i].has_u()) refuse(at + ".u", "is required", "none");
      if (!psd[i].has_passing()) refuse(at + ".passing", "is required", "none");
      const double u = psd[i].u(), passing = psd[i].passing();
      require_in(at + ".u", u, 0.0, 1.0);
      require_in(at + ".passing", passing, 0.0, 1.0);
      if (i > 0 && !(u > psd[i - 1].u()))
        refuse(
            at + ".u",
            "must be greater than psd[" + std::to_string(i - 1) + "].u = " + show(psd[i - 1].u()),
            show(u));
      if (i > 0 && passing < psd[i - 1].passing())
        refuse(at + ".passing",
               "must not be below psd[" + std::to_string(i - 1) +
                   "].passing = " + show(psd[i - 1].passing()),
               show(passing));
    }
    const int last = psd.size() - 1;
    if (psd[0].u() != 0.0) refuse("psd[0].u", "must be 0 (the smallest size)", show(psd[0].u()));
    if (psd[0].passing() != 0.0)
      refuse("psd[0].passing", "must be 0 (no area below the smallest size)",
             show(psd[0].passing()));
    if (psd[last].u() != 1.0)
      refuse(indexed("psd", last) + ".u", "must be 1 (the largest size)", show(psd[last].u()));
    if (psd[last].passing() != 1.0)
      refuse(indexed("psd", last) + ".passing", "must be 1 (all the area below the largest size)",
             show(psd[last].passing()));
  }

  const int particles = study.has_particles() ? study.particles() : d.particles;
  require_int_in("particles", particles, 50, kMaxParticles);
  require_in("friction", study.has_friction() ? study.friction() : d.friction, 0.0, 10.0);
  require_in("wall_friction", study.has_wall_friction() ? study.wall_friction() : d.wall_friction,
             0.0, 10.0);
  require_in_left_open("inertial_number",
                       study.has_inertial_number() ? study.inertial_number() : d.inertial_number,
                       0.0, 1.0);
  require_positive("pressure", study.has_pressure() ? study.pressure() : d.pressure);
  const double target_strain = study.has_target_strain() ? study.target_strain() : d.target_strain;
  require_in_left_open("target_strain", target_strain, 0.0, 100.0);

  const std::size_t runs = static_cast<std::size_t>(study.size_spans_size()) *
                           static_cast<std::size_t>(std::max(study.seeds_size(), 1));
  if (runs > kMaxRunsPerStudy) {
    refuse("seeds",
           "make too many runs: size_spans x seeds must be at most " +
               std::to_string(kMaxRunsPerStudy),
           std::to_string(runs) + " runs");
  }
  std::map<std::uint64_t, int> first_seed;
  for (int i = 0; i < study.seeds_size(); ++i) {
    const auto [at, fresh] = first_seed.emplace(study.seeds(i), i);
    if (!fresh) {
      refuse(indexed("seeds", i), "repeats seeds[" + std::to_string(at->second) + "]",
             std::to_string(study.seeds(i)));
    }
  }

  const auto& solver = study.solver();
  require_in_left_open("solver.time_step",
                       solver.has_time_step() ? solver.time_step() : d.time_step, 0.0, 1.0);
  const double tolerance = solver.has_tolerance() ? solver.tolerance() : d.tolerance;
  require_finite("solver.tolerance", tolerance);
  if (!(tolerance > 0.0 && tolerance < 1.0)) {
    refuse("solver.tolerance", "must be in (0, 1)", show(tolerance));
  }
  require_int_in("solver.max_iterations",
                 solver.has_max_iterations() ? solver.max_iterations() : d.max_iterations, 1,
                 10000000);
  require_in("solver.theta", solver.has_theta() ? solver.theta() : d.theta, 0.5, 1.0);
  if (solver.has_method() && solver.method() != "nlgs" && solver.method() != "anderson")
    refuse("solver.method", "must be \"nlgs\" or \"anderson\"", "\"" + solver.method() + "\"");

  const auto& output = study.output();
  const double every =
      output.has_output_every_strain() ? output.output_every_strain() : d.output_every_strain;
  require_finite("output.output_every_strain", every);
  if (!(every > 0.0 && every <= target_strain)) {
    refuse("output.output_every_strain",
           "must be in (0, target_strain] = (0, " + show(target_strain) + "]", show(every));
  }
  require_positive("output.checkpoint_every_strain", output.has_checkpoint_every_strain()
                                                         ? output.checkpoint_every_strain()
                                                         : d.checkpoint_every_strain);

  require_representative(study, lambda_min, lambda_max, particles);
  require_scalable(study, lambda_min, lambda_max, particles);
}

}  // namespace granular
