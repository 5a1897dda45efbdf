#include "worker/run_command.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <ctime>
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

// The current time as YYYYmmddTHHMMSS (UTC), for the names of files moved aside.
std::string stamp_now() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%dT%H%M%S", &utc);
  return buf;
}

// An archive that cannot be continued: the run stops here, and nothing is replaced, so that
// the frames already computed can still be saved.
[[noreturn]] void refuse_archive(const fs::path& path, const std::string& why) {
  throw std::runtime_error("archive " + path.string() + ": " + why +
                           "; the run cannot continue it (move it aside to start the run again "
                           "without its frames)");
}

// A standalone run's output: files in the output folder. NAME.checkpoint while it runs (it
// resumes from there), NAME.csv with the series so far, and at the end NAME.json (the
// summary) and NAME.final (the final state, for `granular-worker analyze`). With an archive
// header (--archive), NAME.h5 too: the HDF5 archive a served run leaves (docs/archive.md),
// with the same frames (the compressed sample, every checkpoint, the end), for
// `granular-worker analyze` and `export`.
//
// NAME.h5 is open for writing while the run goes on, and a file killed while open can be one
// HDF5 cannot read again. So at every checkpoint the archive, its frame at that step appended,
// is closed and copied to NAME.checkpoint.h5 (through a temporary name) before the checkpoint
// is written, and a resumed run starts from that copy: the pair on disk is always a checkpoint
// and a complete archive that reaches it (one that reaches further is cut back to it).
class FileSink final : public RunSink {
 public:
  FileSink(const fs::path& dir, const std::string& name, std::string label,
           std::optional<archive::ArchiveHeader> header)
      : csv_(dir / (name + ".csv")),
        checkpoint_(dir / (name + ".checkpoint")),
        done_(dir / (name + ".json")),
        final_(dir / (name + ".final")),
        archive_path_(dir / (name + ".h5")),
        kept_archive_(dir / (name + ".checkpoint.h5")),
        header_(std::move(header)),
        label_(label),
        progress_(std::move(label)) {}

  std::unique_ptr<SimpleShear> resume(const RunParams& params) override {
    std::unique_ptr<SimpleShear> run;
    {
      std::ifstream c(checkpoint_, std::ios::binary);
      if (!c) return nullptr;
      try {
        run = std::make_unique<SimpleShear>(SimpleShear::load_checkpoint(c, params));
      } catch (const std::exception& e) {
        spdlog::warn("{}: ignoring checkpoint {} ({})", label_, checkpoint_.string(), e.what());
        return nullptr;
      }
    }
    spdlog::info("{}: resuming from {}", label_, checkpoint_.string());
    // Outside the catch above: an archive that cannot be continued is not a bad checkpoint,
    // and starting afresh would throw the shear done so far away.
    if (header_) resume_archive(*run);
    last_checkpoint_step_ = run->world().stats().steps;
    return run;
  }
  void on_compressed(SimpleShear& run, const CompressionReport&) override {
    if (header_) {
      set_aside(archive_path_);
      set_aside(kept_archive_);
      archive_.emplace(archive::Writer::create(archive_path_, *header_));
      // Whatever phase start_shear() left the run in: a run failing its first row fails here.
      append_frame(run);
    }
    keep(run);
  }
  void on_shear_start(const SimpleShear& run) override {
    progress_.begin(run.world().stats().steps);
  }
  void on_row(const SimpleShear& run, const SeriesRow& row) override {
    if (archive_) archive_->append_series(row);
    progress_.update(run, row);
  }
  void on_checkpoint(SimpleShear& run) override { keep(run); }
  bool should_stop() const override { return g_stop.load(); }
  void on_stopped(SimpleShear& run) override {
    progress_.end();
    if (run.phase() == ShearPhase::Built) {
      spdlog::warn("{}: stopped during the compression; the same command starts it again", label_);
      return;
    }
    keep(run);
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
  // The archive as it stood at the checkpoint: restored from its copy, checked to be this
  // run's and to reach the checkpoint, cut back to it. Throws naming the file when it cannot
  // be; a run resumed without any archive (one that ran without --archive so far) starts a
  // new one with the series so far.
  void resume_archive(const SimpleShear& run) {
    const std::int64_t step = run.world().stats().steps;
    // A copy is written before every checkpoint, so a checkpoint without one comes from a run
    // that had no archive, or from a version that continued NAME.h5 itself.
    const fs::path source = fs::exists(kept_archive_) ? kept_archive_ : archive_path_;
    if (!fs::exists(source)) {
      spdlog::warn(
          "{}: no archive beside {}; {} starts with the series so far, without the "
          "frames before strain {:.3f}",
          label_, checkpoint_.string(), archive_path_.string(), run.strain());
      archive_.emplace(archive::Writer::create(archive_path_, *header_));
      for (const SeriesRow& r : run.series())
        archive_->append_series(r);
      append_frame(run);
      copy_archive();
      return;
    }
    try {
      const archive::Reader reader = archive::Reader::open(source);
      if (reader.header().params_hash != header_->params_hash)
        refuse_archive(source, "it is of the run with parameters hash " +
                                   reader.header().params_hash + ", this run's is " +
                                   header_->params_hash);
      const std::int64_t last =
          reader.frame_count() > 0 ? reader.frame_step(reader.frame_count() - 1) : -1;
      if (last < step)
        refuse_archive(source, "its last frame is at step " + std::to_string(last) +
                                   ", before the checkpoint's step " + std::to_string(step) + " (" +
                                   checkpoint_.string() + ")");
    } catch (const archive::ArchiveError& e) {
      refuse_archive(source, e.what());
    }
    try {
      if (source != archive_path_) {
        const fs::path tmp = archive_path_.string() + ".tmp";
        fs::copy_file(source, tmp, fs::copy_options::overwrite_existing);
        fs::rename(tmp, archive_path_);
      }
      archive_.emplace(archive::Writer::open_append(archive_path_));
      archive_->truncate_after(step);
    } catch (const std::exception& e) {
      archive_.reset();
      refuse_archive(archive_path_,
                     std::string("cannot continue it from ") + source.string() + ": " + e.what());
    }
    last_frame_step_ = step;
  }
  // An archive found where a new one is to be written is renamed, never replaced: it may hold
  // the only copy of frames computed earlier.
  void set_aside(const fs::path& path) {
    if (!fs::exists(path)) return;
    // Two in one second get a counter: rename would replace the first.
    const std::string base = path.string() + ".broken-" + stamp_now();
    fs::path aside = base;
    for (int k = 2; fs::exists(aside); ++k)
      aside = base + "-" + std::to_string(k);
    fs::rename(path, aside);
    spdlog::warn("{}: {} was moved aside to {}; the run starts a new archive", label_,
                 path.string(), aside.string());
  }
  // One frame per step: the compression's end, a checkpoint and a stop can fall on one step.
  void append_frame(const SimpleShear& run) {
    const std::int64_t step = run.world().stats().steps;
    if (step == last_frame_step_) return;
    archive_->append_frame(capture_frame(run));
    last_frame_step_ = step;
  }
  // The archive closed (a complete HDF5 file), copied beside the checkpoint under a temporary
  // name then renamed into place, and opened again to go on.
  void copy_archive() {
    archive_.reset();
    const fs::path tmp = kept_archive_.string() + ".tmp";
    fs::copy_file(archive_path_, tmp, fs::copy_options::overwrite_existing);
    fs::rename(tmp, kept_archive_);
    archive_.emplace(archive::Writer::open_append(archive_path_));
  }
  // A checkpoint: the archive's frame and its copy first, so that the checkpoint on disk never
  // is newer than the copy (a copy newer than the checkpoint is cut back on resume).
  void keep(const SimpleShear& run) {
    const std::int64_t step = run.world().stats().steps;
    // A stop right after a checkpoint (or a compression, or a resume) finds the run where that
    // one left it: its files hold this state already.
    if (step == last_checkpoint_step_) return;
    if (archive_) {
      if (run.phase() == ShearPhase::Shearing) append_frame(run);
      copy_archive();
    }
    write_atomically(checkpoint_, [&](std::ostream& o) { run.save_checkpoint(o); });
    write_csv(csv_, run);
    last_checkpoint_step_ = step;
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
      append_frame(run);
      archive_->write_results(run.steady_state(), run.compression(), result_.dump());
      archive_->finish();
      archive_.reset();
    }
    write_atomically(done_, [&](std::ostream& o) { o << result_.dump(2) << '\n'; });
    // The final state, for `granular-worker analyze`; never resumed from.
    write_atomically(final_, [&](std::ostream& o) { run.save_checkpoint(o); });
    fs::remove(checkpoint_);
    // NAME.h5 is finished; its copy served only a resume. A run finished without --archive
    // keeps the copy: it may be the only whole one of a NAME.h5 killed while open.
    if (header_) fs::remove(kept_archive_);
  }
  const fs::path csv_, checkpoint_, done_, final_, archive_path_, kept_archive_;
  const std::optional<archive::ArchiveHeader> header_;
  std::optional<archive::Writer> archive_;
  const std::string label_;
  Progress progress_;
  json result_;
  std::int64_t last_checkpoint_step_ = -1, last_frame_step_ = -1;
};

int run_study(const RunArgs& a) {
  std::ifstream in(a.study);
  if (!in) {
    std::cerr << "error: cannot read study file " << a.study << "\n";
    return 2;
  }
  std::stringstream text;
  text << in.rdbuf();
  std::vector<StudyRun> runs;
  std::string study_json;  // the study in protobuf's JSON form, for the archives' header
  try {
    const v1::Study study = parse_study_json(text.str());
    study_json = study_to_json(study);
    runs = expand_study(study);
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
    const RunParams& p = runs[i].params;
    const std::string& name = runs[i].name;
    const std::string hash = canonical_run_hash(p);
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
