// Every microstructure descriptor of the paper on one Frame, or on a window of frames
// (docs/analysis.md). One call each:
//
//   FrameAnalysis a = analyze_frame(frame, options);
//   WindowAnalysis w = analyze_window(frames, options);   // e.g. the last 20 % of strain
//
// A window gives the mean and standard deviation over its frames of every scalar of
// FrameAnalysis (for_each_scalar lists them by name), and the distributions of all its frames'
// branches pooled, with their own fits.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "analysis/contact_network.hpp"
#include "analysis/fabric.hpp"
#include "analysis/frame.hpp"
#include "analysis/frame_stress.hpp"
#include "analysis/grain_orientation.hpp"
#include "analysis/shape_classes.hpp"

namespace granular {

struct AnalysisOptions {
  int bins = 36;                 // angular bins on [0, pi)
  double class_width = 1.0;      // width of the shape classes in lambda
  double class_top = 0.0;        // top of the last class; 0: the largest lambda of the frame(s)
  double force_threshold = 0.0;  // active contact: normal force above this
  FitMethod fit = FitMethod::Moments;  // the fits the q/p predictions use
  // Throws std::invalid_argument naming the bad value.
  void validate() const;
};

struct ClassAnalysis {
  double lambda_low = 1.0, lambda_high = 2.0;  // [low, high), the last class closed
  int grains = 0, floating = 0;
  double area_fraction = 0.0;      // share of the grains' area
  double coordination = 0.0;       // Z_lambda
  double floating_fraction = 0.0;  // c0_lambda
  double p = 0.0, q = 0.0;         // p_i, q_i: they add up to p, q
  double q_own = 0.0;              // the class tensor's own deviator
  double q_over_p = 0.0;           // q_i / p: its part of q/p
  double orientation = 0.0;        // mean orientation of its elongated grains, [0, pi)
  double orientation_order = 0.0;
};

struct FrameAnalysis {
  std::int64_t step = 0;
  double time = 0.0, strain = 0.0;
  int grains = 0;
  double solid_fraction = 0.0;
  StressState stress;           // contact sum (the reference)
  StressState particle_stress;  // particle-based sum
  // Connectivity (contact_network.hpp).
  int contact_points = 0, active_points = 0, active_branches = 0, active_wall_contacts = 0;
  int floating = 0, carrying_pairs = 0;
  double coordination = 0.0, floating_fraction = 0.0;
  // Fabric: the distributions, both fits, and the predictions of the selected fit.
  AngularDistributions distributions;
  Anisotropies moments, least_squares;
  FitMethod fit = FitMethod::Moments;
  const Anisotropies& anisotropies() const {
    return fit == FitMethod::Moments ? moments : least_squares;
  }
  double q_over_p_sum = 0.0, q_over_p_root = 0.0;
  std::vector<ClassAnalysis> classes;
  GrainOrientation orientation;  // all elongated grains
};

FrameAnalysis analyze_frame(const Frame& frame, const AnalysisOptions& options);

// Scalars are plain values or axial directions in [0, pi), which a window averages on the
// doubled-angle circle (a direction that wobbles around 0 = pi must not average to pi/2).
enum class ScalarKind : unsigned char { Plain, Axial };

// Calls f(name, value, kind) for every scalar of `a`, in a fixed order. Names are dotted paths
// ("q_over_p", "moments.a_B", "class.0.q", "orientation.mean_angle"), the same for every frame
// analysed with the same class count.
template <class F>
void for_each_scalar(const FrameAnalysis& a, F&& f) {
  using K = ScalarKind;
  f("solid_fraction", a.solid_fraction, K::Plain);
  f("stress.xx", a.stress.xx, K::Plain);
  f("stress.yy", a.stress.yy, K::Plain);
  f("stress.xy", a.stress.xy, K::Plain);
  f("stress.yx", a.stress.yx, K::Plain);
  f("p", a.stress.p, K::Plain);
  f("q", a.stress.q, K::Plain);
  f("q_over_p", a.stress.q_over_p(), K::Plain);
  f("stress.major_angle", a.stress.major_angle, K::Axial);
  f("particle_stress.q_over_p", a.particle_stress.q_over_p(), K::Plain);
  f("coordination", a.coordination, K::Plain);
  f("floating_fraction", a.floating_fraction, K::Plain);
  f("active_branches", double(a.active_branches), K::Plain);
  f("active_points", double(a.active_points), K::Plain);
  f("active_wall_contacts", double(a.active_wall_contacts), K::Plain);
  f("q_over_p_sum", a.q_over_p_sum, K::Plain);
  f("q_over_p_root", a.q_over_p_root, K::Plain);
  auto fits = [&](const std::string& m, const Anisotropies& an) {
    f(m + ".a_B", an.branch.a, K::Plain);
    f(m + ".theta_B", an.branch.theta, K::Axial);
    f(m + ".mean_fn", an.radial_force.mean, K::Plain);
    f(m + ".a_fn", an.radial_force.a, K::Plain);
    f(m + ".theta_fn", an.radial_force.theta, K::Axial);
    f(m + ".a_ft", an.orthoradial_force.a, K::Plain);
    f(m + ".theta_ft", an.orthoradial_force.theta, K::Axial);
    f(m + ".mean_l", an.length.mean, K::Plain);
    f(m + ".a_l", an.length.a, K::Plain);
    f(m + ".theta_l", an.length.theta, K::Axial);
    f(m + ".q_over_p_sum", an.q_over_p_sum(), K::Plain);
    f(m + ".q_over_p_root", an.q_over_p_root(), K::Plain);
  };
  fits("moments", a.moments);
  fits("least_squares", a.least_squares);
  for (std::size_t k = 0; k < a.classes.size(); ++k) {
    const ClassAnalysis& c = a.classes[k];
    const std::string n = "class." + std::to_string(k) + ".";
    f(n + "area_fraction", c.area_fraction, K::Plain);
    f(n + "coordination", c.coordination, K::Plain);
    f(n + "floating_fraction", c.floating_fraction, K::Plain);
    f(n + "p", c.p, K::Plain);
    f(n + "q", c.q, K::Plain);
    f(n + "q_own", c.q_own, K::Plain);
    f(n + "q_over_p", c.q_over_p, K::Plain);
    f(n + "orientation", c.orientation, K::Axial);
    f(n + "orientation_order", c.orientation_order, K::Plain);
  }
  f("orientation.mean_angle", a.orientation.mean_angle, K::Axial);
  f("orientation.order", a.orientation.order, K::Plain);
  f("orientation.mean_inclination", a.orientation.mean_inclination, K::Plain);
}

struct ScalarStat {
  std::string name;
  ScalarKind kind = ScalarKind::Plain;
  // Plain: mean and (population) standard deviation over the frames, as the steady states of
  // protocol/simple_shear.hpp. Axial: the direction of the mean doubled-angle vector, and the
  // root mean square of each frame's difference to it folded into [-pi/2, pi/2).
  // NaN when a frame's value is NaN (a fit that is not determined).
  double mean = 0.0, std = 0.0;
};

struct WindowAnalysis {
  int frames = 0;
  std::int64_t first_step = 0, last_step = 0;
  double strain_from = 0.0, strain_to = 0.0;
  std::vector<ScalarStat> scalars;  // in for_each_scalar order
  // The scalar named `name`; throws std::invalid_argument naming it when there is none.
  const ScalarStat& scalar(std::string_view name) const;
  // The branches of all frames pooled: distributions, both fits, the selected fit's predictions.
  AngularDistributions distributions;
  Anisotropies moments, least_squares;
  FitMethod fit = FitMethod::Moments;
  double q_over_p_sum = 0.0, q_over_p_root = 0.0;
  GrainOrientation orientation;  // pooled over the frames
  std::vector<FrameAnalysis> per_frame;
};

// Throws std::invalid_argument for an empty window, frames with different grain counts (not
// one sample), or what analyze_frame refuses. Every frame gets the same shape classes: up to
// options.class_top, or the largest lambda of all the frames.
WindowAnalysis analyze_window(std::span<const Frame> frames, const AnalysisOptions& options);

}  // namespace granular
