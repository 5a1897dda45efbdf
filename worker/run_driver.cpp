#include "worker/run_driver.hpp"

#include <spdlog/spdlog.h>

#include "worker/run_report.hpp"

namespace granular {

DriveResult drive_run(const RunParams& params, const std::string& params_hash,
                      const DriveOptions& options, RunSink& sink) {
  std::unique_ptr<SimpleShear> run = sink.resume(params);
  if (run) {
    run->set_threads(options.threads);
    spdlog::info("{}: resumed at strain {:.3f}", options.label, run->strain());
  } else {
    run = std::make_unique<SimpleShear>(params);
    run->set_threads(options.threads);
    spdlog::info("{}: {} grains, compressing to p = {}", options.label, params.particles,
                 params.pressure);
    sink.on_compressing(*run);
    CompressionObserver observer;
    observer.on_progress = [&](std::int64_t, double nu, double) {
      sink.on_compression_progress(nu);
    };
    observer.should_stop = [&] { return sink.should_stop(); };
    const CompressionReport c = run->compress(options.compress_steps, observer);
    if (c.stopped) {
      sink.on_stopped(*run);
      return DriveResult::Stopped;
    }
    spdlog::info("{}: compressed in {} steps: nu {:.4f}, p {:.4f}, sxx/syy {:.3f}{}", options.label,
                 c.steps, c.solid_fraction, c.p, c.sxx_over_syy,
                 c.reached ? "" : " (criteria not met within the step budget)");
    sink.on_compressed(*run, c);
  }

  sink.on_shear_start(*run);
  ShearObserver observer;
  observer.on_row = [&](const SeriesRow& r) { sink.on_row(*run, r); };
  observer.on_checkpoint = [&] { sink.on_checkpoint(*run); };
  observer.should_stop = [&] { return sink.should_stop(); };
  if (!run->shear(observer)) {
    if (run->phase() == ShearPhase::Failed) {
      const HealthIssue& failure = *run->health().failure();
      spdlog::error("{}: failed at strain {:.3f}: {}", options.label, failure.strain,
                    failure.message);
      sink.on_failed(*run, failure, run_summary(params, params_hash, *run));
      return DriveResult::Failed;
    }
    sink.on_stopped(*run);
    return DriveResult::Stopped;
  }
  sink.on_finished(*run, run_summary(params, params_hash, *run));
  return DriveResult::Finished;
}

}  // namespace granular
