// The microstructure the report draws (report/microstructure_figures.hpp), fetched from the
// server run by run: the analysis of the run's steady window (QueryFrame with from_strain), and
// the orientation of its elongated grains at each archived frame.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "client/connection.hpp"
#include "report/microstructure_figures.hpp"

namespace granular::client {

// The report's view of a window's analysis JSON (analysis/analysis_json.hpp, to_json of a
// WindowAnalysis): the scalars' means and spreads, the classes, the pooled distributions and
// their moment fits. A value the JSON holds as null (not determined) reads as NaN; a scalar or
// section that is missing throws std::invalid_argument naming it.
report::RunMicro micro_from_window_json(const report::RunKey& key, const nlohmann::json& window);

// Both fetches for one run. `from_strain` is the start of its steady window (RunResult's). The
// analysis uses 36 angular bins and shape classes of width 1 in lambda. Throws ClientError
// (client/rpc_error.hpp) for a failed call, std::invalid_argument for an answer it cannot read.
// Without orientation_history, the window alone (one call; orientation_history left empty).
report::RunMicro fetch_run_micro(Connection& connection, const report::RunKey& key,
                                 double from_strain, bool orientation_history = true);

}  // namespace granular::client
