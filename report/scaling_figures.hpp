// The report of a scaling-method study (docs/campaign.md, "Scaling methods"): how far each
// scaled sample's steady state is from its prototype's (protocol/scaled_samples.hpp), in q/p,
// the solid fraction, Z, c0 and the four anisotropies.
//
// The error of a method is paired by seed: each scaled run minus the prototype run it was made
// from (same study, case, S and seed). A point is the mean of those differences over the
// seeds, its bar twice their standard error; with one seed, twice the root sum of the two runs'
// squared deviations over their windows (the fluctuation in time, not the scatter between
// samples, so a verdict needs two seeds at least).
//
//   scaling_errors                          every difference as a table (HTML and CSV), with
//                                           the prototype's value and the relative error
//   scaling_q_over_p ... scaling_a_length   the difference against the method (1 to 5), one
//                                           series per case and S
//
// The q/p figure also says, per case, S and method, whether the scaled sample's q/p is the
// prototype's within its bar ("agrees") or not ("differs"; "not resolved" with one seed): the
// paper's conclusion is that
// a scaling that discards the size classes changes the strength where the shapes depend on
// the size.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "report/figure.hpp"

namespace granular::report {

// The methods in the order of the figures' x, 1 to 5, as their run names end
// (ScaledSample::key, protocol/scaled_samples.hpp): "scalping-kept", ..., "parallel".
const std::vector<std::string>& scaling_method_keys();
// "scalping, shapes kept", ...
std::string scaling_method_label(const std::string& key);

// One run's values. The anisotropies come from its window's analysis; micro false when the
// report did not fetch it (--steady-only): those columns are then empty and their figures left
// out.
struct ScalingValues {
  std::string run_id;
  MeanStd q_over_p, solid_fraction, coordination, floating_fraction;
  bool micro = false;
  MeanStd a_branch, a_radial, a_orthoradial, a_length;
};

// A scaled run beside its prototype: the prototype's case and S, the seed they share, and the
// study they belong to (two scaling studies of one case and S, at two cuts or grain counts,
// are two series).
struct ScaledPair {
  ShapeCase shape_case = ShapeCase::A;
  double size_span = 0.0;
  std::uint64_t seed = 1;
  std::string study;   // e.g. the study's id; named in the series where the pairs have several
  std::string method;  // a key of scaling_method_keys()
  ScalingValues prototype, scaled;
};

// The figures above, in that order. Throws std::invalid_argument for no pairs, an unknown method, a
// non-finite value, and two pairs of one (case, S, seed, method) from different runs (naming
// the runs).
std::vector<Figure> scaling_figures(const std::vector<ScaledPair>& pairs);

}  // namespace granular::report
