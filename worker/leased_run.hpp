// One run leased from the server, from claim to completion (docs/service.md).
//
// The simulation thread never waits on the network: a reporter thread beside it sends the
// time-series rows, the heartbeats and the checkpoint uploads, and turns the server's replies
// into flags the simulation polls between steps (cancel, lease lost). At every checkpoint the
// run's HDF5 archive (frames and series so far) and its checkpoint go to the server, archive
// first, so a worker taking over after a crash resumes from a consistent pair: it drops any
// archive content newer than the checkpoint and goes on from there.
#pragma once

#include <atomic>
#include <chrono>
#include <filesystem>

#include "granular/v1/service.pb.h"
#include "worker/server_link.hpp"

namespace granular {

enum class RunOutcome { Completed, Failed, Cancelled, LeaseLost, Stopped };
const char* to_string(RunOutcome outcome);

struct LeasedRunOptions {
  std::chrono::milliseconds heartbeat{2000};
  std::chrono::milliseconds metrics_every{1000};  // most often rows are sent
  std::filesystem::path work_dir;                 // the run's files live in work_dir/run_id
  int threads = 1;                                // of the contact solver, per run
};

// Runs the assignment to its end and reports it. Never throws for a failure of the run itself
// (that is reported with FailRun); `stop` asks it to checkpoint and hand the run back.
RunOutcome run_leased(ServerLink& link, const v1::RunAssignment& assignment,
                      const LeasedRunOptions& options, const std::atomic<bool>& stop);

}  // namespace granular
