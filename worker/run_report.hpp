// What a run reports, in the forms its readers want: the run's file name, its summary as JSON
// (the standalone run's output and the service's result details) and its rows and result as
// the service's messages.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "granular/v1/service.pb.h"
#include "protocol/run_params.hpp"
#include "protocol/simple_shear.hpp"
#include "study/metric_row.hpp"
#include "study/study_runs.hpp"

namespace granular {

// Compression, shear and steady-state figures of a finished run.
nlohmann::json run_summary(const RunParams& params, const std::string& params_hash,
                           const SimpleShear& run);

// Run health in the summary ("health": status and issues) and as the result's warnings.
nlohmann::json health_json(const RunHealth& health);

v1::RunResult to_run_result(const RunParams& params, const SimpleShear& run,
                            const nlohmann::json& details);

}  // namespace granular
