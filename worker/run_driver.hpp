// The one loop that takes a run from its parameters to its result, whatever it is run for.
//
// A run is resumed from where its sink says it stands, or built and compressed afresh, then
// sheared to its target strain; what it produces on the way (rows, checkpoints, the result)
// goes to a RunSink. `granular-worker run` hands it a sink that writes files
// (worker/run_command.cpp); `granular-worker serve` one that reports to the server and
// uploads to it (worker/leased_run.cpp). The sink is called from the simulation thread, once
// per row or checkpoint at most, never per step.
#pragma once

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "protocol/run_params.hpp"
#include "protocol/simple_shear.hpp"

namespace granular {

// Where a run's output goes, and who decides when it stops.
class RunSink {
 public:
  virtual ~RunSink() = default;

  // The run as an earlier attempt left it (from a checkpoint), or null to start afresh.
  virtual std::unique_ptr<SimpleShear> resume(const RunParams& params) = 0;
  // A new sample is drawn and about to be compressed.
  virtual void on_compressing(const SimpleShear&) {}
  // Every few steps of the compression.
  virtual void on_compression_progress(double /*solid_fraction*/) {}
  // The compression ended (criteria met or step budget spent): the state to keep before the
  // shear begins.
  virtual void on_compressed(SimpleShear& run, const CompressionReport& report) = 0;
  // The shear starts or continues from `run`'s state.
  virtual void on_shear_start(const SimpleShear&) {}
  virtual void on_row(const SimpleShear& run, const SeriesRow& row) = 0;
  // Every checkpoint_every_strain of shear: the state to keep so that the run can resume.
  virtual void on_checkpoint(SimpleShear& run) = 0;
  // Asked between steps (compression and shear).
  virtual bool should_stop() const = 0;
  // should_stop() ended the run early: `run` is where it stood (its phase says whether the
  // compression was finished).
  virtual void on_stopped(SimpleShear& run) = 0;
  // Run health ended the shear (`failure`, protocol/run_health.hpp): the run is not a result.
  // `summary` is run_summary() as it stands.
  virtual void on_failed(SimpleShear& run, const HealthIssue& failure,
                         const nlohmann::json& summary) = 0;
  // The target strain is reached; `summary` is run_summary() (worker/run_report.hpp).
  virtual void on_finished(SimpleShear& run, const nlohmann::json& summary) = 0;
};

struct DriveOptions {
  int threads = 1;                  // of the contact solver (SimpleShear::set_threads)
  std::int64_t compress_steps = 0;  // step budget of the compression; 0: from the time step
  std::string label;                // names the run in log lines
};

enum class DriveResult { Finished, Stopped, Failed };

// Runs `params` (whose canonical hash is `params_hash`) to its end, until the sink asks it to
// stop, or until run health ends it. Throws what the protocol throws (std::invalid_argument for
// parameters it cannot run) and what the sink throws.
DriveResult drive_run(const RunParams& params, const std::string& params_hash,
                      const DriveOptions& options, RunSink& sink);

}  // namespace granular
