#include "worker/run_command.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "archive/archive.hpp"
#include "protocol/capture_frame.hpp"
#include "protocol/simple_shear.hpp"
#include "study/study_error.hpp"
#include "study/study_json.hpp"
#include "study/study_runs.hpp"
#include "worker/run_driver.hpp"

namespace granular {

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

std::atomic<bool> g_stop{false};

void on_signal(int) {
  g_stop = true;
}

struct RunArgs {
  std::string study;
  std::string out;
  std::int64_t compress_steps = 0;
  int threads = 1;
  bool archive = false;
};

// Writes through a temporary file and a rename, so a kill never leaves half a file.
template <class F>
void write_atomically(const fs::path& path, F&& write) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
    write(out);
    out.flush();
    if (!out) throw std::runtime_error("write failed: " + tmp.string());
  }
  fs::rename(tmp, path);
}

void write_csv(const fs::path& path, const SimpleShear& run) {
  write_atomically(path, [&](std::ostream& out) {
    const auto& cols = series_columns();
    for (std::size_t i = 0; i < cols.size(); ++i)
      out << (i ? "," : "") << cols[i];
    out << '\n';
    for (const SeriesRow& r : run.series())
      out << series_csv_line(r) << '\n';
  });
}

// A progress line on stderr: in place on a terminal, one line every few seconds otherwise.
class Progress {
 public:
  explicit Progress(std::string label) : label_(std::move(label)), tty_(isatty(2) != 0) {}
  void update(const SimpleShear& run, const SeriesRow& r) {
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < std::chrono::milliseconds(tty_ ? 250 : 5000) &&
        run.strain() < run.params().target_strain)
      return;
    const double el = std::chrono::duration<double>(now - start_).count();
    const double steps = double(r.step - first_step_);
    const double rate = el > 0.0 ? steps / el : 0.0;
    const double left_steps =
        double(run.shear_steps_total()) * (1.0 - run.strain() / run.params().target_strain);
    const double left = rate > 0.0 ? std::max(0.0, left_steps / rate) : 0.0;
    std::fprintf(stderr, "%s%s: strain %.3f/%.3f  q/p %.4f  nu %.4f  %.0f steps/s  %s left%s",
                 tty_ ? "\r" : "", label_.c_str(), run.strain(), run.params().target_strain,
                 r.q_over_p, r.solid_fraction, rate, duration(left).c_str(), tty_ ? "   " : "\n");
    last_ = now;
  }
  void begin(std::int64_t step) {
    first_step_ = step;
    start_ = last_ = std::chrono::steady_clock::now();
  }
  void end() {
    if (tty_) std::fprintf(stderr, "\n");
  }

 private:
  static std::string duration(double s) {
    char buf[32];
    if (s >= 3600)
      std::snprintf(buf, sizeof buf, "%.1f h", s / 3600);
    else if (s >= 60)
      std::snprintf(buf, sizeof buf, "%.1f min", s / 60);
    else
      std::snprintf(buf, sizeof buf, "%.0f s", s);
    return buf;
  }
  std::string label_;
  bool tty_;
  std::int64_t first_step_ = 0;
  std::chrono::steady_clock::time_point start_, last_;
};

// A standalone run's output: files in the output folder. NAME.checkpoint while it runs (it
// resumes from there), NAME.csv with the series so far, and at the end NAME.json (the
// summary) and NAME.final (the final state, for `granular-worker analyze`). With an archive
// header (--archive), NAME.h5 too: the HDF5 archive a served run leaves (docs/archive.md),
// with the same frames (the compressed sample, every checkpoint, the end), for
// `granular-worker analyze` and `export`.
class FileSink final : public RunSink {
 public:
  FileSink(const fs::path& dir, const std::string& name, std::string label,
           std::optional<archive::ArchiveHeader> header)
      : csv_(dir / (name + ".csv")),
        checkpoint_(dir / (name + ".checkpoint")),
        done_(dir / (name + ".json")),
        final_(dir / (name + ".final")),
        archive_path_(dir / (name + ".h5")),
        header_(std::move(header)),
        label_(label),
        progress_(std::move(label)) {}

  std::unique_ptr<SimpleShear> resume(const RunParams& params) override {
    std::ifstream c(checkpoint_, std::ios::binary);
    if (!c) return nullptr;
    try {
      auto run = std::make_unique<SimpleShear>(SimpleShear::load_checkpoint(c, params));
      spdlog::info("{}: resuming from {}", label_, checkpoint_.string());
      if (header_) resume_archive(*run);
      return run;
    } catch (const std::exception& e) {
      spdlog::warn("{}: ignoring checkpoint {} ({})", label_, checkpoint_.string(), e.what());
      return nullptr;
    }
  }
  void on_compressed(SimpleShear& run, const CompressionReport&) override {
    if (header_) {
      archive_.emplace(archive::Writer::create(archive_path_, *header_));
      archive_->append_frame(capture_frame(run));
    }
    save(run);
  }
  void on_shear_start(const SimpleShear& run) override {
    progress_.begin(run.world().stats().steps);
  }
  void on_row(const SimpleShear& run, const SeriesRow& row) override {
    if (archive_) archive_->append_series(row);
    progress_.update(run, row);
  }
  void on_checkpoint(SimpleShear& run) override {
    save(run);
    write_csv(csv_, run);
    // At the checkpoint's step: a resumed run keeps this frame (truncate_after).
    if (archive_ && run.phase() == ShearPhase::Shearing) archive_->append_frame(capture_frame(run));
  }
  bool should_stop() const override { return g_stop.load(); }
  void on_stopped(SimpleShear& run) override {
    progress_.end();
    if (run.phase() == ShearPhase::Built) {
      spdlog::warn("{}: stopped during the compression; the same command starts it again", label_);
      return;
    }
    on_checkpoint(run);
    spdlog::warn("{}: stopped at strain {:.3f}; run the same command again to resume", label_,
                 run.strain());
  }
  void on_finished(SimpleShear& run, const nlohmann::json& summary) override {
    finish(run, summary, "SUCCEEDED", "");
  }
  // Kept like a finished run (NAME.json says FAILED and why): the same command would fail it
  // again the same way, so it is not run again; NAME.final holds the state it failed in.
  void on_failed(SimpleShear& run, const HealthIssue& failure,
                 const nlohmann::json& summary) override {
    finish(run, summary, "FAILED", failure.check + ": " + failure.message);
  }
  const json& result() const { return result_; }

 private:
  // The archive beside the checkpoint, cut back to it; a new one with the series so far when
  // there is none or it cannot be opened (the frames before the checkpoint are then lost).
  void resume_archive(const SimpleShear& run) {
    const std::int64_t step = run.world().stats().steps;
    if (fs::exists(archive_path_)) {
      try {
        archive_.emplace(archive::Writer::open_append(archive_path_));
        archive_->truncate_after(step);
        return;
      } catch (const std::exception& e) {
        archive_.reset();
        spdlog::warn("{}: cannot continue {} ({}); starting it again", label_,
                     archive_path_.string(), e.what());
      }
    }
    archive_.emplace(archive::Writer::create(archive_path_, *header_));
    for (const SeriesRow& r : run.series())
      archive_->append_series(r);
  }
  void save(const SimpleShear& run) {
    write_atomically(checkpoint_, [&](std::ostream& o) { run.save_checkpoint(o); });
  }
  void finish(const SimpleShear& run, const nlohmann::json& summary, const char* state,
              const std::string& error) {
    progress_.end();
    write_csv(csv_, run);
    result_ = summary;
    result_["state"] = state;
    if (!error.empty()) result_["error"] = error;
    result_["series_csv"] = csv_.string();
    if (archive_) {
      result_["archive"] = archive_path_.string();
      archive_->append_frame(capture_frame(run));
      archive_->write_results(run.steady_state(), run.compression(), result_.dump());
      archive_->finish();
      archive_.reset();
    }
    write_atomically(done_, [&](std::ostream& o) { o << result_.dump(2) << '\n'; });
    // The final state, for `granular-worker analyze`; never resumed from.
    write_atomically(final_, [&](std::ostream& o) { run.save_checkpoint(o); });
    fs::remove(checkpoint_);
  }
  const fs::path csv_, checkpoint_, done_, final_, archive_path_;
  const std::optional<archive::ArchiveHeader> header_;
  std::optional<archive::Writer> archive_;
  const std::string label_;
  Progress progress_;
  json result_;
};

int run_study(const RunArgs& a) {
  std::ifstream in(a.study);
  if (!in) {
    std::cerr << "error: cannot read study file " << a.study << "\n";
    return 2;
  }
  std::stringstream text;
  text << in.rdbuf();
  std::vector<RunParams> runs;
  std::string study_json;  // the study in protobuf's JSON form, for the archives' header
  try {
    const v1::Study study = parse_study_json(text.str());
    study_json = study_to_json(study);
    runs = expand_runs(study);
  } catch (const StudyError& e) {
    std::cerr << "error: " << a.study << ": " << e.what() << "\n";
    return 2;
  }
  const fs::path dir(a.out);
  fs::create_directories(dir);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  json results = json::array();
  int failed = 0;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const RunParams& p = runs[i];
    const std::string name = run_name(p), hash = canonical_run_hash(p);
    const fs::path done = dir / (name + ".json");
    const std::string label =
        "run " + std::to_string(i + 1) + "/" + std::to_string(runs.size()) + " " + name;
    if (std::ifstream d(done); d) {
      json prev = json::parse(d, nullptr, false);
      if (!prev.is_discarded() && prev.value("params_hash", "") == hash) {
        spdlog::info("{}: already computed ({}), reusing the stored result", label, done.string());
        if (prev.value("state", "SUCCEEDED") != "SUCCEEDED") ++failed;
        results.push_back(prev);
        continue;
      }
    }
    std::optional<archive::ArchiveHeader> header;
    if (a.archive) {
      header.emplace();
      header->software_version = GRANULAR_VERSION;
      header->study_json = study_json;
      header->run_name = name;
      header->params_hash = hash;
      header->params_text = canonical_run_text(p);
      header->particles = p.particles;
      header->size_span = p.size_span;
      header->seed = p.seed;
      header->shape_case = to_string(p.shape_case);
    }
    FileSink sink(dir, name, label, std::move(header));
    try {
      const DriveOptions options{a.threads, a.compress_steps, label};
      const DriveResult r = drive_run(p, hash, options, sink);
      if (r == DriveResult::Stopped) return 130;
      if (r == DriveResult::Failed) ++failed;
      results.push_back(sink.result());
    } catch (const std::exception& e) {
      // The run could not go on (the engine refused a state it reached): the study's other
      // runs still run, and this one is reported failed. Nothing is kept, so the same command
      // tries it again.
      spdlog::error("{}: failed: {}", label, e.what());
      ++failed;
      results.push_back({{"case", to_string(p.shape_case)},
                         {"size_span", p.size_span},
                         {"seed", p.seed},
                         {"params_hash", hash},
                         {"state", "FAILED"},
                         {"error", e.what()}});
    }
  }
  std::cout << json{{"study", a.study}, {"runs", results}}.dump(2) << std::endl;
  return failed > 0 ? 1 : 0;
}

}  // namespace

void register_run_command(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand("run", "Run every run of a study here, without a server");
  cmd->add_option("study", args->study, "Study file (the study message in protobuf JSON)")
      ->required();
  cmd->add_option("--out", args->out, "Folder for time series, checkpoints and results")
      ->required();
  cmd->add_option("--compress-steps", args->compress_steps,
                  "Step budget of the compression (default: from the time step)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--threads", args->threads,
                  "Threads of the contact solver per run (docs/performance.md, parallel solve)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  cmd->add_flag("--archive", args->archive,
                "Also write each run's HDF5 archive, <out>/<name>.h5 (docs/archive.md), for "
                "`analyze` and `export`");
  cmd->callback([args] { std::exit(run_study(*args)); });
}

}  // namespace granular
