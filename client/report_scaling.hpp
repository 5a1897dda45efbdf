// A scaling-method study's runs as the report pairs them (report/scaling_figures.hpp): each
// scaled run beside the prototype it was made from, found by the names the study's expansion
// gives them (study/study_runs.hpp, expand_study), with their steady values and, unless
// steady_only, the anisotropies of their steady windows (fetched from the server).
#pragma once

#include <string>
#include <vector>

#include "client/connection.hpp"
#include "granular/v1/service.pb.h"
#include "report/scaling_figures.hpp"

namespace granular::client {

struct ScalingRuns {
  std::vector<report::ScaledPair> pairs;
  int unpaired = 0;  // scaled runs left out: they or their prototype have no result
};

// The pairs of one scaling study (record.study().has_scaling()) from its results. Throws
// ClientError (client/rpc_error.hpp) for a failed call or a stored study that no longer
// expands.
ScalingRuns scaling_runs(Connection& connection, const granular::v1::StudyRecord& record,
                         const granular::v1::GetResultsResponse& results, bool steady_only);

}  // namespace granular::client
