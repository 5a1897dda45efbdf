// A scaling-method study's runs as the report pairs them (report/scaling_figures.hpp): each
// scaled run beside the prototype it was made from, found by the names the server stored for
// them (the prototype's name and "-" and the method, study/study_runs.hpp), with their steady
// values and, unless steady_only, the anisotropies of their steady windows (fetched from the
// server).
#pragma once

#include <string>
#include <vector>

#include "client/connection.hpp"
#include "granular/v1/service.pb.h"
#include "report/scaling_figures.hpp"

namespace granular::client {

struct ScalingRuns {
  std::vector<report::ScaledPair> pairs;
  int unpaired = 0;  // scaled runs with a result left out: their prototype has none
};

// The pairs of one scaling study (record.study().has_scaling()) from its results, each with
// the study's id. Throws ClientError (client/rpc_error.hpp) for a failed call, an analysis it
// cannot read, and results that contradict each other (two of one name, a scaled run of
// another seed than its prototype's).
ScalingRuns scaling_runs(Connection& connection, const granular::v1::StudyRecord& record,
                         const granular::v1::GetResultsResponse& results, bool steady_only);

}  // namespace granular::client
