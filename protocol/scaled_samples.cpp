#include "protocol/scaled_samples.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "protocol/sample.hpp"

namespace granular {

const char* to_string(ScalingMethod m) {
  switch (m) {
    case ScalingMethod::Scalping:
      return "scalping";
    case ScalingMethod::Replacement:
      return "replacement";
    case ScalingMethod::Parallel:
      return "parallel";
  }
  return "?";
}

const char* to_string(ScaledShapes s) {
  return s == ScaledShapes::Kept ? "kept" : "redrawn";
}

std::string ScaledSample::label() const {
  if (method == ScalingMethod::Parallel) return "parallel gradation";
  return std::string(to_string(method)) + ", shapes " + to_string(shapes);
}

std::string ScaledSample::key() const {
  if (method == ScalingMethod::Parallel) return "parallel";
  return std::string(to_string(method)) + "-" + to_string(shapes);
}

namespace {

[[noreturn]] void refuse(const std::string& field, const std::string& rule, double got) {
  std::ostringstream os;
  os.precision(17);
  os << "scaled samples: " << field << " must be " << rule << " (got " << got << ")";
  throw std::invalid_argument(os.str());
}

// The prototype's grains per unit of solid area, times its count: the solid area to keep.
double solid_area(const RunParams& p) {
  return p.particles * sample_scale(p).mean_area;
}

// The count of `scaled` (in its unit, f prototype units long) for the solid area `area` (in
// prototype units), at least what its span needs.
int count_for(const RunParams& scaled, double f, double area) {
  const SampleScale s = sample_scale(scaled);
  const double n = std::round(area / (s.mean_area * f * f));
  if (!(n <= kMaxParticles))
    throw std::invalid_argument("scaled samples: the prototype's solid area takes " +
                                std::to_string(n) + " grains in a scaled sample, more than " +
                                std::to_string(kMaxParticles));
  return std::max(s.min_particles, static_cast<int>(n));
}

}  // namespace

std::vector<ScaledSample> scaled_samples(const RunParams& prototype, double cut) {
  if (prototype.shape_case == ShapeCase::Custom)
    throw std::invalid_argument("scaled samples: the prototype's case must be A or B (got CUSTOM)");
  if (!prototype.psd.empty())
    throw std::invalid_argument(
        "scaled samples: the prototype must have the uniform grading (its psd has " +
        std::to_string(prototype.psd.size()) + " points)");
  if (!(prototype.size_span > 0.0))
    refuse("size_span", "above 0 (one size has nothing to cut)", prototype.size_span);
  if (!(cut > 0.5 && cut < 1.0)) refuse("cut", "in (0.5, 1)", cut);
  if (prototype.particles < 1 || prototype.particles > kMaxParticles)
    refuse("particles", "in [1, " + std::to_string(kMaxParticles) + "]", prototype.particles);
  const double area = solid_area(prototype);  // validates the rest as draw_grains does

  const double s = prototype.size_span;
  const double dmin = 1.0 - s, dmax = 1.0 + s;
  const double dc = dmin + cut * (dmax - dmin);
  const double cut_span = (dc - dmin) / (dc + dmin);
  const double cut_unit = 0.5 * (dmin + dc);  // d_bar' of the cut range
  const double band = 2.0 * cut - 1.0;        // u_b, in the prototype's u
  const auto lambda = [&](double u) { return lambda_of_u(prototype, u); };

  std::vector<ScaledSample> out;
  const auto add = [&](ScalingMethod m, ScaledShapes shapes, RunParams p, double f) {
    p.particles = count_for(p, f, area);
    out.push_back({m, shapes, std::move(p), f});
  };
  // The cut range [dmin, d_c] as a run of its own: u' = u / cut.
  RunParams cut_run = prototype;
  cut_run.size_span = cut_span;
  RunParams kept = cut_run;
  kept.shape_case = ShapeCase::Custom;
  kept.custom_lambda = {{0.0, lambda(0.0)}, {1.0, lambda(cut)}};

  // Scalping: the uniform grading of the cut range. Redrawn, the grain at area quantile u'
  // takes the prototype's lambda at its own quantile u = u': the prototype's case on the range.
  add(ScalingMethod::Scalping, ScaledShapes::Kept, kept, cut_unit);
  add(ScalingMethod::Scalping, ScaledShapes::Redrawn, cut_run, cut_unit);

  // Replacement: the area below u_b as it was, the band [u_b, cut] holding its own and the
  // removed area, so the grading rises from u_b (passing u_b) to 1 over the band.
  const std::vector<std::pair<double, double>> psd = {{0.0, 0.0}, {band / cut, band}, {1.0, 1.0}};
  RunParams replaced_kept = kept;
  replaced_kept.psd = psd;
  add(ScalingMethod::Replacement, ScaledShapes::Kept, replaced_kept, cut_unit);
  // Redrawn: the grain at u' has area quantile F'(u'), piecewise linear with the table, so its
  // lambda is the prototype's at u = F'(u'): a table through the grading's points.
  RunParams replaced_redrawn = cut_run;
  replaced_redrawn.psd = psd;
  replaced_redrawn.shape_case = ShapeCase::Custom;
  replaced_redrawn.custom_lambda = {
      {0.0, lambda(0.0)}, {band / cut, lambda(band)}, {1.0, lambda(1.0)}};
  add(ScalingMethod::Replacement, ScaledShapes::Redrawn, replaced_redrawn, cut_unit);

  // Parallel gradation: the prototype itself in the unit 1 / (dmax / d_c).
  add(ScalingMethod::Parallel, ScaledShapes::Kept, prototype, dc / dmax);
  return out;
}

}  // namespace granular
