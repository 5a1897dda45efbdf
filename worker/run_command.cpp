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
#include <sstream>

#include "proto/study_error.hpp"
#include "proto/study_json.hpp"
#include "proto/study_runs.hpp"
#include "solver/simple_shear.hpp"
#include "worker/run_report.hpp"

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

int run_study(const RunArgs& a) {
  std::ifstream in(a.study);
  if (!in) {
    std::cerr << "error: cannot read study file " << a.study << "\n";
    return 2;
  }
  std::stringstream text;
  text << in.rdbuf();
  std::vector<RunParams> runs;
  try {
    runs = expand_runs(parse_study_json(text.str()));
  } catch (const StudyError& e) {
    std::cerr << "error: " << a.study << ": " << e.what() << "\n";
    return 2;
  }
  const fs::path dir(a.out);
  fs::create_directories(dir);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  json results = json::array();
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const RunParams& p = runs[i];
    const std::string name = run_name(p), hash = canonical_run_hash(p);
    const fs::path csv = dir / (name + ".csv"), chk = dir / (name + ".checkpoint"),
                   done = dir / (name + ".json");
    const std::string label =
        "run " + std::to_string(i + 1) + "/" + std::to_string(runs.size()) + " " + name;
    if (std::ifstream d(done); d) {
      json prev = json::parse(d, nullptr, false);
      if (!prev.is_discarded() && prev.value("params_hash", "") == hash) {
        spdlog::info("{}: already computed ({}), reusing the stored result", label, done.string());
        results.push_back(prev);
        continue;
      }
    }
    std::unique_ptr<SimpleShear> run;
    if (std::ifstream c(chk, std::ios::binary); c) {
      try {
        run = std::make_unique<SimpleShear>(SimpleShear::load_checkpoint(c, p));
        run->set_threads(a.threads);
        spdlog::info("{}: resuming from {} at strain {:.3f}", label, chk.string(), run->strain());
      } catch (const std::exception& e) {
        spdlog::warn("{}: ignoring checkpoint {} ({})", label, chk.string(), e.what());
      }
    }
    try {
      if (!run) {
        run = std::make_unique<SimpleShear>(p);
        run->set_threads(a.threads);
        spdlog::info("{}: {} grains, compressing to p = {}", label, p.particles, p.pressure);
        const CompressionReport c = run->compress(a.compress_steps);
        spdlog::info("{}: compressed in {} steps: nu {:.4f}, p {:.4f}, sxx/syy {:.3f}{}", label,
                     c.steps, c.solid_fraction, c.p, c.sxx_over_syy,
                     c.reached ? "" : " (criteria not met within the step budget)");
        write_atomically(chk, [&](std::ostream& o) { run->save_checkpoint(o); });
      }
      Progress progress(label);
      progress.begin(run->world().stats().steps);
      ShearObserver obs;
      obs.on_row = [&](const SeriesRow& r) { progress.update(*run, r); };
      obs.on_checkpoint = [&] {
        write_atomically(chk, [&](std::ostream& o) { run->save_checkpoint(o); });
        write_csv(csv, *run);
      };
      obs.should_stop = [] { return g_stop.load(); };
      const bool finished = run->shear(obs);
      progress.end();
      if (!finished) {
        write_atomically(chk, [&](std::ostream& o) { run->save_checkpoint(o); });
        write_csv(csv, *run);
        spdlog::warn("{}: stopped at strain {:.3f}; run the same command again to resume", label,
                     run->strain());
        return 130;
      }
      write_csv(csv, *run);
      json summary = run_summary(p, hash, *run);
      summary["series_csv"] = csv.string();
      write_atomically(done, [&](std::ostream& o) { o << summary.dump(2) << '\n'; });
      // The final state, for `granular-worker analyze`; never resumed from.
      write_atomically(dir / (name + ".final"), [&](std::ostream& o) { run->save_checkpoint(o); });
      fs::remove(chk);
      results.push_back(summary);
    } catch (const std::invalid_argument& e) {
      std::cerr << "error: " << label << ": " << e.what() << "\n";
      return 2;
    }
  }
  std::cout << json{{"study", a.study}, {"runs", results}}.dump(2) << std::endl;
  return 0;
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
  cmd->callback([args] { std::exit(run_study(*args)); });
}

}  // namespace granular
