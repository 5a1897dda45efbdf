#include "study/paper_campaign.hpp"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "protocol/run_params.hpp"
#include "protocol/sample.hpp"
#include "study/study_validation.hpp"

namespace granular {

namespace {

namespace v1 = granular::v1;

// What the two scales share, and what sets them apart.
constexpr int kSpans = 10;  // S = 0, 0.1, ..., 0.9
constexpr double kLambdaMin = 1.0, kLambdaMax = 5.0;
constexpr double kFriction = 0.4;
// The solver settings, written here rather than taken from the defaults of RunParams, so that
// the campaign's study texts, and the request ids made from them, do not change when a default
// does. They are the study's settings; docs/accuracy.md certifies no cheaper ones.
constexpr double kTimeStep = 2e-3, kTolerance = 1.666e-4, kTheta = 0.5;
constexpr int kMaxIterations = 10000;
constexpr const char* kMethod = "anderson";

struct Scale {
  double inertial_number, target_strain, output_every_strain, checkpoint_every_strain;
};

Scale scale_values(CampaignScale scale) {
  return scale == CampaignScale::Full ? Scale{1e-3, 4.0, 0.01, 0.1} : Scale{1e-2, 1.0, 0.01, 0.1};
}

// The grains a run at this case and span gets at this scale.
int particles_for(CampaignScale scale, ShapeCase shape_case, double size_span) {
  if (scale == CampaignScale::Full) return kFullParticles;
  RunParams p;
  p.shape_case = shape_case;
  p.size_span = size_span;
  p.lambda_min = kLambdaMin;
  p.lambda_max = kLambdaMax;
  return std::max(kReducedMinParticles, sample_scale(p).min_particles);
}

std::string span_text(double s) {
  char text[16];
  std::snprintf(text, sizeof text, "%.1f", s);
  return text;
}

// The cut as a name shows it: "0.75".
std::string cut_text(double cut) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", cut);
  return text;
}

v1::Study make_study(CampaignScale scale, ShapeCase shape_case, const std::vector<double>& spans,
                     int particles, int seeds) {
  const Scale values = scale_values(scale);
  const bool a = shape_case == ShapeCase::A;
  v1::Study study;
  std::string name = std::string("paper ") + to_string(scale) + ", case " + (a ? "A" : "B") +
                     ", S " + span_text(spans.front());
  if (spans.size() > 1) name += " to " + span_text(spans.back());
  study.set_name(name);
  study.set_description(std::string("The paper's campaign (docs/campaign.md), ") +
                        to_string(scale) + " scale: case " +
                        (a ? "A (large grains elongated)" : "B (large grains round)") +
                        ", lambda 1 to 5, " + std::to_string(particles) +
                        " grains, I = " + (scale == CampaignScale::Full ? "1e-3" : "1e-2") +
                        ", shear to " + (scale == CampaignScale::Full ? "400 %" : "100 %") + ".");
  study.set_case_(a ? v1::Study::A : v1::Study::B);
  for (const double s : spans)
    study.add_size_spans(s);
  study.set_lambda_min(kLambdaMin);
  study.set_lambda_max(kLambdaMax);
  study.set_particles(particles);
  study.set_friction(kFriction);
  study.set_wall_friction(kFriction);
  study.set_inertial_number(values.inertial_number);
  study.set_pressure(1.0);
  study.set_target_strain(values.target_strain);
  for (int seed = 1; seed <= seeds; ++seed)
    study.add_seeds(static_cast<std::uint64_t>(seed));
  v1::SolverSettings* solver = study.mutable_solver();
  solver->set_time_step(kTimeStep);
  solver->set_tolerance(kTolerance);
  solver->set_max_iterations(kMaxIterations);
  solver->set_theta(kTheta);
  solver->set_method(kMethod);
  v1::OutputSettings* output = study.mutable_output();
  output->set_output_every_strain(values.output_every_strain);
  output->set_checkpoint_every_strain(values.checkpoint_every_strain);
  return study;
}

}  // namespace

const char* to_string(CampaignScale scale) {
  return scale == CampaignScale::Full ? "full" : "reduced";
}

CampaignScale parse_campaign_scale(std::string_view text) {
  if (text == "reduced") return CampaignScale::Reduced;
  if (text == "full") return CampaignScale::Full;
  throw std::invalid_argument("campaign scale must be reduced or full (got \"" + std::string(text) +
                              "\")");
}

void check_seeds(const CampaignOptions& options) {
  if (options.seeds < 1 || options.seeds > 1000)
    throw std::invalid_argument("campaign seeds must be in [1, 1000] (got " +
                                std::to_string(options.seeds) + ")");
}

std::vector<v1::Study> paper_campaign(const CampaignOptions& options) {
  check_seeds(options);
  std::vector<v1::Study> studies;
  for (const ShapeCase shape_case : {ShapeCase::A, ShapeCase::B}) {
    // Consecutive spans that need the same count share a study.
    std::vector<double> spans;
    int particles = 0;
    for (int i = 0; i < kSpans; ++i) {
      const double s = i / 10.0;
      const int n = particles_for(options.scale, shape_case, s);
      if (!spans.empty() && n != particles) {
        studies.push_back(make_study(options.scale, shape_case, spans, particles, options.seeds));
        spans.clear();
      }
      spans.push_back(s);
      particles = n;
    }
    studies.push_back(make_study(options.scale, shape_case, spans, particles, options.seeds));
  }
  return studies;
}

std::vector<v1::Study> scaling_campaign(const CampaignOptions& options) {
  check_seeds(options);
  std::vector<double> spans;
  if (options.scale == CampaignScale::Full)
    spans.assign(std::begin(kFullScalingSpans), std::end(kFullScalingSpans));
  else
    spans.push_back(kReducedScalingSpan);
  std::vector<v1::Study> studies;
  for (const ShapeCase shape_case : {ShapeCase::A, ShapeCase::B}) {
    int particles = 0;
    for (const double s : spans)
      particles = std::max(particles, particles_for(options.scale, shape_case, s));
    v1::Study study = make_study(options.scale, shape_case, spans, particles, options.seeds);
    study.set_name("scaling " + study.name().substr(std::string("paper ").size()) + ", cut " +
                   cut_text(options.cut));
    study.set_description(
        study.description() +
        " A scaling-method study: beside each run, its samples scalped, truncated with "
        "replacement (each with the shapes kept or redrawn) and in parallel gradation, cut at "
        "u = " +
        cut_text(options.cut) + ".");
    study.mutable_scaling()->set_cut(options.cut);
    validate_study(study);
    studies.push_back(std::move(study));
  }
  return studies;
}

}  // namespace granular
