// Range checks of a study, before any run of it reaches the queue (docs/service.md).
#pragma once

#include <cstddef>

#include "granular/v1/study.pb.h"
#include "study/study_error.hpp"

namespace granular {

// Limits beyond the physical ranges, so that no absurd study reaches the queue.
inline constexpr std::size_t kMaxRunsPerStudy = 100000;  // size_spans x seeds
inline constexpr std::size_t kMaxCustomLambdaPoints = 1000;
inline constexpr std::size_t kMaxPsdPoints = 1000;
inline constexpr std::size_t kMaxScalingSpans = 100;  // size_spans of a scaling study
inline constexpr std::size_t kMaxNameBytes = 256;
inline constexpr std::size_t kMaxDescriptionBytes = 65536;

// Throws StudyError naming the first bad field (in the order below) and its value, e.g.
// "size_spans[1] must be in [0, 0.95] (got 1.2)", field "size_spans[1]". Fields not given are
// checked at their defaults (protocol/run_params.hpp), so an explicit target_strain below the
// default output_every_strain is refused on output.output_every_strain. NaN and infinities
// are refused everywhere.
//
//   name, description  at most kMaxNameBytes / kMaxDescriptionBytes bytes
//   case               A, B or CUSTOM (unspecified or an unknown number refused)
//   size_spans         at least one; each S in [0, 0.95]; no S twice (-0 and 0 are one S);
//                      in a scaling study at most kMaxScalingSpans, no two alike to 3 decimals
//   lambda_min         in [1, 10]                 (checked for every case)
//   lambda_max         in [lambda_min, 10]        (checked for every case)
//   custom_lambda      CUSTOM: 1 to kMaxCustomLambdaPoints points, each with u and lambda
//                      given, u in [0, 1] strictly ascending, lambda in [1, 10];
//                      A or B: must be empty (lambda_min/lambda_max are still checked for
//                      CUSTOM, and carried into the runs, though the table replaces them)
//   psd                empty, or 2 to kMaxPsdPoints points, each with u and passing given, u
//                      in [0, 1] strictly ascending from 0 to 1, passing in [0, 1] never
//                      decreasing from 0 to 1
//   particles          in [50, 200000], and, checked after every other field, at least the
//                      min_particles of sample_scale (protocol/sample.hpp) for every S: enough
//                      grains for a packed cell kMinCellInLongestGrains longest grains wide and
//                      high (the message names the S that needs the most and the count)
//   friction, wall_friction  in [0, 10]
//   inertial_number    in (0, 1]
//   pressure           > 0
//   target_strain      in (0, 100]
//   seeds              no seed twice; size_spans x seeds at most kMaxRunsPerStudy runs
//   solver.time_step   in (0, 1]
//   solver.tolerance   in (0, 1)
//   solver.max_iterations  in [1, 10^7]
//   solver.theta       in [0.5, 1]
//   solver.method      "nlgs" or "anderson"
//   output.output_every_strain      in (0, target_strain]
//   output.checkpoint_every_strain  > 0
//   scaling            (a scaling study, checked last) scaling.cut in (0.5, 1), default
//                      kDefaultScalingCut; case A or B; psd empty (or the uniform table);
//                      every S above 0;
//                      size_spans x seeds x (1 + kScaledSamples) at most kMaxRunsPerStudy;
//                      every scaled sample within kMaxParticles (refused on particles)
void validate_study(const granular::v1::Study& study);

}  // namespace granular
