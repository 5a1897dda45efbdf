// What the server accepts as a run's result (CompleteRun), before it is stored or served to
// other studies as a reused result. A worker, honest or not, may send a result with no steady
// window, a compression that never reached its criteria without saying so, or values no granular
// flow can have (NaN, which the store would keep as NULL and copy to reused runs; q/p 99; a solid
// fraction of -1). Such a result is refused, naming the field; the run stays the worker's to fail.
#pragma once

#include <string>

#include "granular/v1/service.pb.h"

namespace granular::server {

// Throws StudyError (study/study_error.hpp) naming the first field out of its range:
//  - rows >= 1 (a steady window was averaged); compression_reached, or else run health's
//    "compression" warning among the warnings;
//  - every mean and deviation finite, deviations >= 0;
//  - solid_fraction and compression_solid_fraction in (0, 1); q_over_p in [0, 2]; p > 0;
//    coordination in [0, 50]; floating_fraction in [0, 1]; from_strain >= 0;
//  - the solve checks (balance_yy, balance_xy, unbalanced_mean, unbalanced_max) finite or NaN
//    (NaN: an older worker's rows without them), capped_fraction in [0, 1] or NaN.
void check_result(const v1::RunResult& result);

// A double in a refusal: every digit (%.17g), so the value named is the value sent.
std::string exact(double v);

}  // namespace granular::server
