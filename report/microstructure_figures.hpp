// The report's figures of the steady microstructure (docs/campaign.md, "The report"), from the
// analysis of each run's archived frames over its steady window (analysis/frame_analysis.hpp,
// analyze_window; the server computes it, `QueryFrame` with `from_strain`):
//
//   coordination_by_class_A / _B   Z_lambda against lambda, one series per S     (paper Fig. 9)
//   floating_by_class_A / _B       c0_lambda against lambda, one series per S    (Fig. 10b, c)
//   polar_branches_A / _B ...      P_B, <f'_n>, <f'_t>, <l> against theta, fits  (Figs. 13-15)
//   anisotropies_A / _B            a_B, a_fn, a_ft, a_l against S                (Fig. 16)
//   directions_A / _B              theta_B, theta_fn, theta_ft, theta_l against S (Fig. 17)
//   q_over_p_predictions           measured q/p and both predictions against S   (Fig. 18)
//   class_strength_A / _B          q_i / p of each shape class against S         (Fig. 19)
//   orientation                    mean orientation of the elongated grains against S
//   orientation_strain_A / _B      the same against the shear strain, one series per S
//
// Points and bars as the steady figures (report/figure.hpp, make_point): the mean over the
// seeds, twice its standard error, or with one seed twice the run's deviation over its window.
// Directions are axial, averaged on the doubled-angle circle, in degrees. Each figure carries
// the paper's stated values and the verdicts of its stated trends (report/trend_check.hpp).
#pragma once

#include <string>
#include <vector>

#include "report/figure.hpp"

namespace granular::report {

// One shape class of a run: [lambda_low, lambda_high), its window means.
struct ClassSteady {
  double lambda_low = 1.0, lambda_high = 2.0;
  MeanStd coordination, floating_fraction, q_over_p;
};

// An angular distribution on the bins of [0, pi), pooled over the window, and its fit:
// mean (1 + a cos 2(theta - theta0)), or -mean a sin 2(theta - theta0) for the orthoradial
// force (picture/polar_plot.hpp).
struct PolarSteady {
  std::vector<double> values;
  double mean = 0.0, a = 0.0, theta = 0.0;  // theta in radians
};

struct RunMicro : RunKey {
  MeanStd q_over_p;                     // of the frames' contact stress
  MeanStd q_over_p_sum, q_over_p_root;  // the two predictions from the anisotropies
  MeanStd a_branch, a_radial, a_orthoradial, a_length;
  MeanStd theta_branch, theta_radial, theta_orthoradial, theta_length;  // radians, axial
  MeanStd orientation;  // mean orientation of the elongated grains, radians, axial
  std::vector<ClassSteady> classes;
  PolarSteady branch, radial_force, orthoradial_force, length;
  // The mean orientation of the elongated grains at each archived frame of the shear.
  struct OrientationAt {
    double strain = 0.0, angle = 0.0;  // radians, axial
  };
  std::vector<OrientationAt> orientation_history;
};

// Every figure above that the runs give data for, in that order (a case without runs has no
// figures of its own). Throws std::invalid_argument for what distinct_runs refuses, and for a
// run whose values are not finite or whose distributions have different bin counts (naming
// the run).
std::vector<Figure> microstructure_figures(const std::vector<RunMicro>& runs);

}  // namespace granular::report
