#include "worker/leased_run.hpp"
#include "protocol/capture_frame.hpp"

#include <google/protobuf/util/json_util.h>
#include <spdlog/spdlog.h>

#include <condition_variable>
#include <deque>
#include <fstream>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>
#include <vector>

#include "analysis/frame.hpp"
#include "archive/archive.hpp"
#include "protocol/simple_shear.hpp"
#include "study/study_runs.hpp"
#include "worker/run_driver.hpp"
#include "worker/run_report.hpp"

namespace granular {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// How long the reporter waits after a failed report before it tries again.
constexpr std::chrono::milliseconds kRetryPause{1000};

// Sends what the simulation produces, off the simulation thread.
class Reporter {
 public:
  Reporter(ServerLink& link, std::string run_id, const LeasedRunOptions& options)
      : link_(link), run_id_(std::move(run_id)), options_(options) {
    thread_ = std::thread([this] { loop(); });
  }
  ~Reporter() { abandon(); }

  void set_progress(const v1::RunProgress& progress) {
    std::lock_guard lock(mutex_);
    progress_ = progress;
  }
  void add_row(const SeriesRow& row) {
    std::lock_guard lock(mutex_);
    rows_.push_back(to_metric_row(row));
  }
  // Staged copies to send in this order; a set still waiting is replaced (only the newest
  // consistent pair matters) and its files removed.
  void queue_uploads(std::vector<std::pair<std::string, fs::path>> files) {
    std::lock_guard lock(mutex_);
    for (const auto& [kind, path] : uploads_)
      fs::remove(path);
    uploads_ = std::move(files);
    wake_.notify_one();
  }
  // Sends everything pending, then ends the thread.
  void drain() {
    {
      std::lock_guard lock(mutex_);
      draining_ = true;
      wake_.notify_one();
    }
    if (thread_.joinable()) thread_.join();
  }
  // Ends the thread without sending what is left (the run is no longer ours to report).
  void abandon() {
    {
      std::lock_guard lock(mutex_);
      quit_ = true;
      wake_.notify_one();
    }
    if (thread_.joinable()) thread_.join();
    for (const auto& [kind, path] : uploads_)
      fs::remove(path);
    uploads_.clear();
  }
  bool cancelled() const { return cancelled_; }
  bool lease_lost() const { return lease_lost_; }

 private:
  // A cancelled run comes back with lease_ok false too: the store has ended it already.
  void take(const v1::HeartbeatResponse& reply) {
    if (reply.cancel())
      cancelled_ = true;
    else if (!reply.lease_ok())
      lease_lost_ = true;
  }

  void loop() {
    auto last_beat = Clock::now();
    std::unique_lock lock(mutex_);
    for (;;) {
      wake_.wait_for(lock, options_.metrics_every,
                     [&] { return quit_ || draining_ || !uploads_.empty(); });
      if (quit_) return;
      std::vector<v1::MetricRow> rows(std::make_move_iterator(rows_.begin()),
                                      std::make_move_iterator(rows_.end()));
      rows_.clear();
      auto uploads = std::move(uploads_);
      uploads_.clear();
      bool failed = false;
      const v1::RunProgress progress = progress_;
      const bool draining = draining_;
      lock.unlock();
      try {
        if (!rows.empty()) {
          take(link_.report_metrics(run_id_, rows, progress));
          rows.clear();
          last_beat = Clock::now();
        } else if (Clock::now() - last_beat >= options_.heartbeat || draining) {
          take(link_.heartbeat(run_id_, progress));
          last_beat = Clock::now();
        }
        // A cancelled run is no longer ours: its uploads would be refused as from a worker
        // without the lease, and the run would read as lost instead of cancelled.
        // One file at a time, each taken off the list once sent or dropped: after a failure
        // only the ones not yet sent go back in the queue.
        // The whole set goes when one file of it cannot be sent: the archive and the checkpoint
        // are a pair, and a checkpoint sent without its archive would leave the server a
        // checkpoint newer than its archive. Returns the files dropped, for the log.
        const auto drop_set = [&uploads] {
          std::string dropped;
          for (const auto& [other_kind, other_path] : uploads) {
            dropped += (dropped.empty() ? "" : ", ") + other_kind + " " + other_path.string();
            std::error_code ignored;
            fs::remove(other_path, ignored);
          }
          uploads.clear();
          return dropped;
        };
        while (!uploads.empty()) {
          const auto [kind, path] = uploads.front();
          if (!fs::exists(path)) {
            // Nothing can send a file that is gone; retrying it would fail forever.
            spdlog::error("run {}: its {} {} is gone from disk; dropped its set ({})", run_id_,
                          kind, path.string(), drop_set());
            break;
          }
          try {
            if (!cancelled_) link_.upload(run_id_, kind, path);
          } catch (const RpcError& e) {
            // The server refused the file itself (server/artifact_check.hpp): sending it again
            // would be refused again. The run goes on; its final archive decides its end.
            if (e.code != grpc::StatusCode::INVALID_ARGUMENT) throw;
            spdlog::error("run {}: the server refused its {}: {}; dropped its set ({})", run_id_,
                          kind, e.what(), drop_set());
            break;
          }
          fs::remove(path);
          uploads.erase(uploads.begin());
        }
      } catch (const LeaseLost& e) {
        // The store may end a cancelled run between this worker's heartbeat and its upload: a
        // heartbeat says which it was (a cancelled run's reply carries the cancel).
        if (!cancelled_) {
          try {
            take(link_.heartbeat(run_id_, progress));
          } catch (const std::exception& asked) {
            spdlog::warn("run {}: could not ask whether it was cancelled: {}", run_id_,
                         asked.what());
          }
        }
        if (!cancelled_) {
          spdlog::warn("run {}: {}", run_id_, e.what());
          lease_lost_ = true;
        }
      } catch (const Stopping&) {
        lock.lock();
        return;
      } catch (const std::exception& e) {
        spdlog::warn("run {}: report failed, will retry in {} ms: {}", run_id_, kRetryPause.count(),
                     e.what());
        failed = true;
      }
      lock.lock();
      // What could not be sent goes back in front of what came meanwhile.
      rows_.insert(rows_.begin(), std::make_move_iterator(rows.begin()),
                   std::make_move_iterator(rows.end()));
      if (uploads_.empty()) uploads_ = std::move(uploads);
      // A worker asked to stop still sends its rows: drain() delivers them before the
      // hand-back, and the run resumes after the last one (dropped rows would be a gap).
      if (lease_lost_ || cancelled_) {
        rows_.clear();
        return;
      }
      if (draining_ && rows_.empty() && uploads_.empty()) return;
      // The wait above wakes at once while uploads are queued (and always while draining): a
      // failure that is not the network's (with_retry waits those out), such as a disk error,
      // would be retried in a tight loop that spins a core and floods the log.
      if (failed) wake_.wait_for(lock, kRetryPause, [&] { return quit_; });
    }
  }

  ServerLink& link_;
  const std::string run_id_;
  const LeasedRunOptions options_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<v1::MetricRow> rows_;
  std::vector<std::pair<std::string, fs::path>> uploads_;
  v1::RunProgress progress_;
  bool draining_ = false, quit_ = false;
  std::atomic<bool> cancelled_{false}, lease_lost_{false};
  std::thread thread_;
};

archive::ArchiveHeader header_of(const v1::RunAssignment& a, const RunParams& p) {
  archive::ArchiveHeader h;
  h.software_version = GRANULAR_VERSION;
  google::protobuf::util::JsonPrintOptions json;
  json.preserve_proto_field_names = true;
  (void)google::protobuf::util::MessageToJsonString(a.study(), &h.study_json, json);
  h.run_name = a.name().empty() ? run_name(p) : a.name();  // a scaled sample's is its own
  h.params_hash = a.params_hash();
  h.params_text = canonical_run_text(p);
  h.particles = p.particles;
  h.size_span = p.size_span;
  h.seed = p.seed;
  h.shape_case = to_string(p.shape_case);
  return h;
}

// The parameters the server stored for the run: one hash to check them, no expansion of the
// study. The size span and seed the assignment names beside them must agree.
RunParams params_of(const v1::RunAssignment& a) {
  RunParams p = canonical_run_params(a.params_text(), a.params_hash());
  if (p.size_span != a.size_span() || p.seed != a.seed())
    throw std::invalid_argument("run " + a.run_id() + ": the assignment names S " +
                                std::to_string(a.size_span()) + " seed " +
                                std::to_string(a.seed()) + ", its parameters S " +
                                std::to_string(p.size_span) + " seed " + std::to_string(p.seed));
  return p;
}

// The simulation side of one leased run: the run driver's sink for the server. Rows and
// uploads go through the reporter thread; the archive is written here, on the simulation
// thread.
class LeasedRun final : public RunSink {
 public:
  LeasedRun(ServerLink& link, const v1::RunAssignment& a, const LeasedRunOptions& options,
            const std::atomic<bool>& stop)
      : link_(link),
        a_(a),
        stop_(stop),
        dir_(options.work_dir / a.run_id()),
        threads_(options.threads),
        reporter_(link, a.run_id(), options) {
    fs::create_directories(dir_);
    progress_.set_run_id(a.run_id());
    progress_.set_name(a.name());
    progress_.set_worker(link.worker_id());
    progress_.set_state(v1::RUN_STATE_RUNNING);
  }

  RunOutcome execute() {
    params_ = params_of(a_);
    progress_.set_target_strain(params_.target_strain);
    const DriveOptions options{threads_, 0, "run " + a_.run_id() + " (" + a_.name() + ")"};
    drive_run(params_, a_.params_hash(), options, *this);
    return outcome_;
  }

  // Ends the reporter without sending and removes the run's files.
  void discard() {
    reporter_.abandon();
    archive_.reset();
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }

  // Picks up where the previous attempt's last checkpoint left it. Null if there is none, or
  // the server's checkpoint is missing or unusable (the run then starts afresh).
  std::unique_ptr<SimpleShear> resume(const RunParams& params) override {
    progress_.set_phase("preparing");
    reporter_.set_progress(progress_);
    if (!a_.has_checkpoint()) return nullptr;
    const fs::path chk = dir_ / "checkpoint", arc = dir_ / "archive.h5";
    std::unique_ptr<SimpleShear> run;
    try {
      if (!link_.download(a_.run_id(), "checkpoint", chk)) return nullptr;
      std::ifstream in(chk, std::ios::binary);
      run = std::make_unique<SimpleShear>(SimpleShear::load_checkpoint(in, params));
    } catch (const Stopping&) {
      throw;
    } catch (const std::exception& e) {
      spdlog::warn("run {}: cannot resume from the server's checkpoint ({}); starting afresh",
                   a_.run_id(), e.what());
      return nullptr;
    }
    const std::int64_t step = run->world().stats().steps;
    // The checkpoint holds this state already: a stop before the first step must not write it
    // again (its frame would be a second one at this step).
    last_checkpoint_step_ = step;
    if (link_.download(a_.run_id(), "archive", arc)) {
      archive_.emplace(archive::Writer::open_append(arc));
      archive_->truncate_after(step);
      // The frame at the checkpoint's step was written before the archive was sent.
      last_frame_step_ = step;
    } else {
      spdlog::warn("run {}: no archive beside the checkpoint; frames before strain {:.3f} are lost",
                   a_.run_id(), run->strain());
      archive_.emplace(archive::Writer::create(arc, header_of(a_, params)));
      for (const SeriesRow& r : run->series())
        archive_->append_series(r);
    }
    return run;
  }

  void on_compressing(const SimpleShear&) override {
    progress_.set_phase("compressing");
    reporter_.set_progress(progress_);
  }
  void on_compression_progress(double solid_fraction) override {
    progress_.set_solid_fraction(solid_fraction);
    reporter_.set_progress(progress_);
  }
  void on_compressed(SimpleShear& run, const CompressionReport&) override {
    archive_.emplace(archive::Writer::create(dir_ / "archive.h5", header_of(a_, params_)));
    // The compressed sample's frame, whatever phase start_shear() left the run in (a run that
    // fails its first row is Failed, and its failure frame is this one).
    append_frame(run);
    checkpoint(run);
  }
  void on_shear_start(const SimpleShear& run) override {
    shear_start_ = Clock::now();
    first_step_ = run.world().stats().steps;
  }
  void on_row(const SimpleShear& run, const SeriesRow& r) override {
    reporter_.add_row(r);
    archive_->append_series(r);
    const double seconds = std::chrono::duration<double>(Clock::now() - shear_start_).count();
    const double rate = seconds > 0.0 ? double(r.step - first_step_) / seconds : 0.0;
    progress_.set_phase("shearing");
    progress_.set_strain(r.strain);
    progress_.set_q_over_p(r.q_over_p);
    progress_.set_solid_fraction(r.solid_fraction);
    progress_.set_steps_per_second(rate);
    const double left =
        double(run.shear_steps_total()) * (1.0 - run.strain() / params_.target_strain);
    progress_.set_seconds_left(rate > 0.0 ? std::max(0.0, left / rate) : 0.0);
    reporter_.set_progress(progress_);
  }
  void on_checkpoint(SimpleShear& run) override { checkpoint(run); }
  bool should_stop() const override {
    return stop_ || reporter_.cancelled() || reporter_.lease_lost();
  }

  void on_stopped(SimpleShear& run) override {
    if (reporter_.lease_lost()) {
      outcome_ = RunOutcome::LeaseLost;
      return;
    }
    if (reporter_.cancelled()) {
      outcome_ = RunOutcome::Cancelled;
      return;
    }
    // Asked to stop: hand the run back with what it has, for another worker to resume.
    const bool compressed = run.phase() != ShearPhase::Built;
    if (compressed) checkpoint(run);
    reporter_.drain();
    link_.fail(a_.run_id(),
               "worker " + link_.worker_id() + " stopped; the run resumes from " +
                   (compressed ? "its checkpoint at strain " + std::to_string(run.strain())
                               : std::string("the start")));
    outcome_ = RunOutcome::Stopped;
  }

  // Run health ended it: the archive (the state it failed in, for a look at why) goes to the
  // server, then the run is failed for good (another attempt would fail the same way).
  void on_failed(SimpleShear& run, const HealthIssue& failure,
                 const nlohmann::json& details) override {
    append_frame(run);
    archive_->write_results(run.steady_state(), run.compression(), details.dump());
    archive_->finish();
    archive_.reset();
    reporter_.drain();
    if (reporter_.cancelled()) {  // the cancel came with the last rows
      outcome_ = RunOutcome::Cancelled;
      return;
    }
    if (reporter_.lease_lost()) {
      outcome_ = RunOutcome::LeaseLost;
      return;
    }
    link_.upload(a_.run_id(), "archive", dir_ / "archive.h5");
    link_.fail(a_.run_id(), "run health: " + failure.check + ": " + failure.message,
               /*permanent=*/true);
    outcome_ = RunOutcome::Failed;
  }

  void on_finished(SimpleShear& run, const nlohmann::json& details) override {
    append_frame(run);
    archive_->write_results(run.steady_state(), run.compression(), details.dump());
    archive_->finish();
    archive_.reset();
    progress_.set_phase("uploading");
    progress_.set_seconds_left(0.0);
    reporter_.set_progress(progress_);
    reporter_.drain();            // every row reaches the server before the result
    if (reporter_.cancelled()) {  // the cancel came with the last rows
      outcome_ = RunOutcome::Cancelled;
      return;
    }
    if (reporter_.lease_lost()) {
      outcome_ = RunOutcome::LeaseLost;
      return;
    }
    link_.upload(a_.run_id(), "archive", dir_ / "archive.h5");
    v1::RunResult result = to_run_result(params_, run, details);
    result.set_run_id(a_.run_id());
    result.set_name(a_.name());
    link_.complete(a_.run_id(), result);
    outcome_ = RunOutcome::Completed;
  }

 private:
  // A frame in the archive, the checkpoint on disk, and copies of both queued for upload.
  void checkpoint(const SimpleShear& run) {
    // A stop seen right after a checkpoint (one at the end of the compression, or a periodic one
    // while SIGTERM arrived) finds the run at the same step: that checkpoint already holds this
    // state, and its upload files, which may be on their way to the server, have this step's
    // names. Writing them again would overwrite a file being sent, and the reporter, removing
    // the sent copies, would then retry the newly queued ones, gone from disk, until killed.
    const std::int64_t step = run.world().stats().steps;
    if (step == last_checkpoint_step_) return;
    last_checkpoint_step_ = step;
    const fs::path chk = dir_ / "checkpoint", arc = dir_ / "archive.h5";
    {
      std::ofstream out(dir_ / "checkpoint.tmp", std::ios::binary | std::ios::trunc);
      run.save_checkpoint(out);
      out.flush();
      if (!out) throw std::runtime_error("cannot write " + (dir_ / "checkpoint.tmp").string());
    }
    fs::rename(dir_ / "checkpoint.tmp", chk);
    if (run.phase() == ShearPhase::Shearing) append_frame(run);
    archive_.reset();  // closed, so the copy is a complete HDF5 file
    const std::string tag = std::to_string(step);
    const fs::path up_arc = dir_ / ("upload-" + tag + ".h5"), up_chk = dir_ / ("upload-" + tag);
    fs::copy_file(arc, up_arc, fs::copy_options::overwrite_existing);
    fs::copy_file(chk, up_chk, fs::copy_options::overwrite_existing);
    archive_.emplace(archive::Writer::open_append(arc));
    reporter_.queue_uploads({{"archive", up_arc}, {"checkpoint", up_chk}});
  }

  // One frame per step: the compression's end, a checkpoint and a stop can all fall on the
  // same step, and two frames at one step would be two entries at one time for a reader.
  void append_frame(const SimpleShear& run) {
    const std::int64_t step = run.world().stats().steps;
    if (step == last_frame_step_) return;
    archive_->append_frame(capture_frame(run));
    last_frame_step_ = step;
  }

  ServerLink& link_;
  const v1::RunAssignment& a_;
  const std::atomic<bool>& stop_;
  const fs::path dir_;
  int threads_;
  Reporter reporter_;
  RunParams params_;
  std::optional<archive::Writer> archive_;
  v1::RunProgress progress_;
  Clock::time_point shear_start_;
  std::int64_t first_step_ = 0;
  std::int64_t last_checkpoint_step_ = -1;
  std::int64_t last_frame_step_ = -1;
  RunOutcome outcome_ = RunOutcome::Stopped;
};

}  // namespace

const char* to_string(RunOutcome outcome) {
  switch (outcome) {
    case RunOutcome::Completed:
      return "completed";
    case RunOutcome::Failed:
      return "failed";
    case RunOutcome::Cancelled:
      return "cancelled";
    case RunOutcome::LeaseLost:
      return "lease lost";
    case RunOutcome::Stopped:
      return "stopped";
  }
  return "?";
}

RunOutcome run_leased(ServerLink& link, const v1::RunAssignment& assignment,
                      const LeasedRunOptions& options, const std::atomic<bool>& stop) {
  spdlog::info("run {} ({}): leased, attempt {}{}", assignment.run_id(), assignment.name(),
               assignment.attempt(), assignment.has_checkpoint() ? ", resuming" : "");
  LeasedRun run(link, assignment, options, stop);
  RunOutcome outcome;
  try {
    outcome = run.execute();
  } catch (const Stopping&) {
    outcome = RunOutcome::Stopped;
  } catch (const LeaseLost& e) {
    spdlog::warn("run {}: {}", assignment.run_id(), e.what());
    outcome = RunOutcome::LeaseLost;
  } catch (const std::exception& e) {
    spdlog::error("run {} ({}): failed: {}", assignment.run_id(), assignment.name(), e.what());
    run.discard();
    // A result or an archive that the server refused as invalid would be refused again on
    // another attempt: the run is deterministic.
    const auto* rpc = dynamic_cast<const RpcError*>(&e);
    const bool refused_result = rpc != nullptr && rpc->code == grpc::StatusCode::INVALID_ARGUMENT &&
                                (rpc->call == "CompleteRun" || rpc->call == "UploadArtifact");
    try {
      link.fail(assignment.run_id(), e.what(), refused_result);
    } catch (const std::exception& report) {
      spdlog::error("run {}: could not report the failure: {}", assignment.run_id(), report.what());
    }
    return RunOutcome::Failed;
  }
  run.discard();
  spdlog::info("run {} ({}): {}", assignment.run_id(), assignment.name(), to_string(outcome));
  return outcome;
}

}  // namespace granular
