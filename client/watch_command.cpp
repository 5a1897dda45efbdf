#include "client/watch_command.hpp"

#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <memory>
#include <thread>

#include "client/rpc_error.hpp"
#include "client/safe_output.hpp"
#include "client/table.hpp"

namespace granular::client {

namespace v1 = granular::v1;

namespace {

struct TerminalSize {
  std::size_t columns = 80, rows = 24;
};

TerminalSize terminal_size() {
  TerminalSize size;
  winsize ws{};
  if (ioctl(STDERR_FILENO, TIOCGWINSZ, &ws) == 0 && ws.ws_col > 0 && ws.ws_row > 0) {
    size.columns = ws.ws_col;
    size.rows = ws.ws_row;
  }
  return size;
}

std::string clock_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  localtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S", &tm);
  return buf;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool finished(v1::RunState s) {
  return s == v1::RUN_STATE_SUCCEEDED || s == v1::RUN_STATE_FAILED || s == v1::RUN_STATE_CANCELLED;
}

// Whether the run's numbers mean anything: before its first report they are zeros. A run
// queued again after a lost lease keeps its last report (it resumes from a checkpoint).
bool measured(const v1::RunProgress& run) {
  return run.strain() > 0.0;
}

std::string printf_string(const char* format, double value) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, value);
  return buf;
}

// The exit code of a study's final event.
int outcome(const v1::StudyEvent& event, std::ostream& err) {
  const v1::StudyRecord& study = event.study();
  const v1::RunCounts& c = study.counts();
  err << "study " << study.id() << ' ' << state_name(study.state()) << ": " << counts_text(c)
      << '\n';
  for (const v1::RunProgress& run : event.runs())
    if (run.state() == v1::RUN_STATE_FAILED)
      err << "  run " << run.name() << " failed"
          << (run.last_error().empty() ? "" : ": " + run.last_error()) << '\n';
  if (c.failed() > 0 || c.cancelled() > 0) return kExitFailure;
  return study.state() == v1::RUN_STATE_SUCCEEDED ? 0 : kExitFailure;
}

}  // namespace

std::string progress_bar(double fraction, std::size_t width) {
  if (!(fraction > 0.0)) fraction = 0.0;  // also NaN
  fraction = std::min(fraction, 1.0);
  const auto filled =
      std::min(width, static_cast<std::size_t>(std::floor(fraction * static_cast<double>(width))));
  return "[" + std::string(filled, '#') + std::string(width - filled, '-') + "]";
}

std::string format_eta(double seconds) {
  if (!std::isfinite(seconds) || seconds <= 0.0) return "--";
  // Whole seconds, rounded up: "0s" left would read as done.
  const auto s = static_cast<long long>(std::ceil(std::min(seconds, 1e9)));
  char buf[32];
  if (s < 60)
    std::snprintf(buf, sizeof buf, "%llds", s);
  else if (s < 3600)
    std::snprintf(buf, sizeof buf, "%lldm%02llds", s / 60, s % 60);
  else if (s < 86400)
    std::snprintf(buf, sizeof buf, "%lldh%02lldm", s / 3600, (s % 3600) / 60);
  else
    std::snprintf(buf, sizeof buf, "%lldd%02lldh", s / 86400, (s % 86400) / 3600);
  return buf;
}

double run_fraction(const v1::RunProgress& run) {
  if (run.state() == v1::RUN_STATE_SUCCEEDED) return 1.0;
  if (!(run.target_strain() > 0.0) || !(run.strain() > 0.0)) return 0.0;
  return std::min(1.0, run.strain() / run.target_strain());
}

std::string render_progress_line(const v1::RunProgress& run, std::size_t name_width,
                                 std::size_t bar_width) {
  const double fraction = run_fraction(run);
  const bool m = measured(run);
  const bool running = run.state() == v1::RUN_STATE_RUNNING;
  std::string name = run.name().empty() ? run.run_id() : run.name();
  if (display_width(name) < name_width) name += std::string(name_width - display_width(name), ' ');

  std::string state = lower(state_name(run.state()));
  if (running && !run.phase().empty()) state = run.phase();
  const std::string strain =
      (m ? printf_string("%.3f", run.strain()) : std::string("-")) + "/" +
      (run.target_strain() > 0.0 ? printf_string("%.3f", run.target_strain()) : "-");

  // The state comes right after the bar: a narrow terminal cuts the line's end, and what a
  // run is doing matters more than its speed.
  char text[256];
  std::snprintf(text, sizeof text, "%3d%%  %-11s  %-11s  q/p %-5s  ν %-5s  %6s steps/s  ETA %s",
                static_cast<int>(std::floor(fraction * 100.0)), state.c_str(), strain.c_str(),
                m ? printf_string("%.3f", run.q_over_p()).c_str() : "-",
                m ? printf_string("%.3f", run.solid_fraction()).c_str() : "-",
                running && run.steps_per_second() > 0.0
                    ? printf_string("%.0f", run.steps_per_second()).c_str()
                    : "-",
                running ? format_eta(run.seconds_left()).c_str() : "--");
  std::string line = name + "  " + progress_bar(fraction, bar_width) + ' ' + text;
  if (run.state() == v1::RUN_STATE_FAILED && !run.last_error().empty())
    line += "  " + run.last_error();
  return line;
}

std::vector<std::string> render_watch_frame(const v1::StudyEvent& event, std::size_t columns,
                                            std::size_t rows) {
  const v1::StudyRecord& study = event.study();
  std::vector<std::string> lines;
  std::string title = "study " + study.id();
  if (!study.study().name().empty()) title += " \"" + study.study().name() + "\"";
  lines.push_back(title);
  std::string status = state_name(study.state());
  if (study.cancel_requested() && !finished(study.state())) status += " (cancelling)";
  lines.push_back(status + "  " + counts_text(study.counts()));

  const auto& runs = event.runs();
  const std::size_t n = static_cast<std::size_t>(runs.size());
  // Two header lines, and one line kept free below the frame so that the cursor's line never
  // scrolls the frame's top away.
  const std::size_t room = rows > 4 ? rows - 3 : 1;
  std::vector<bool> shown(n, true);
  std::size_t hidden = 0;
  if (n > room) {
    // Running runs first, then the others in study order, one line kept for the remark.
    std::fill(shown.begin(), shown.end(), false);
    std::size_t budget = room > 1 ? room - 1 : 0;
    for (int pass = 0; pass < 2; ++pass)
      for (std::size_t i = 0; i < n && budget > 0; ++i) {
        const bool running = runs[static_cast<int>(i)].state() == v1::RUN_STATE_RUNNING;
        if (!shown[i] && (pass == 1 || running)) {
          shown[i] = true;
          --budget;
        }
      }
    hidden = static_cast<std::size_t>(std::count(shown.begin(), shown.end(), false));
  }
  std::size_t name_width = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (shown[i])
      name_width = std::max(name_width, display_width(runs[static_cast<int>(i)].name()));
  // The bar takes the room the widest line leaves (an error message aside), 10 to 30 cells.
  std::size_t widest = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (shown[i]) {
      v1::RunProgress bare = runs[static_cast<int>(i)];
      bare.clear_last_error();
      widest = std::max(widest, display_width(render_progress_line(bare, name_width, 0)));
    }
  const std::size_t bar_width =
      columns > widest ? std::clamp<std::size_t>(columns - widest, 10, 30) : 10;
  for (std::size_t i = 0; i < n; ++i)
    if (shown[i])
      lines.push_back(render_progress_line(runs[static_cast<int>(i)], name_width, bar_width));
  if (hidden > 0) lines.push_back("... and " + std::to_string(hidden) + " more runs");

  for (std::string& line : lines)
    line = truncate_display(line, columns);
  return lines;
}

std::string render_event_summary(const v1::StudyEvent& event) {
  const v1::StudyRecord& study = event.study();
  double done = 0.0, total = 0.0;
  for (const v1::RunProgress& run : event.runs()) {
    if (finished(run.state()) && run.state() != v1::RUN_STATE_SUCCEEDED) continue;
    done += run_fraction(run);
    total += 1.0;
  }
  std::string line =
      "study " + study.id() + ' ' + state_name(study.state()) + ": " + counts_text(study.counts());
  if (total > 0.0)
    line += "; strain " + std::to_string(static_cast<int>(std::floor(100.0 * done / total))) +
            "% of target";
  return line;
}

WatchDisplay::WatchDisplay(std::ostream& err, bool terminal,
                           std::chrono::milliseconds line_interval)
    : err_(err), terminal_(terminal), line_interval_(line_interval) {}

void WatchDisplay::show(const v1::StudyEvent& event) {
  if (terminal_)
    redraw(event);
  else
    write_lines(event);
}

void WatchDisplay::redraw(const v1::StudyEvent& event) {
  const TerminalSize size = terminal_size();
  const std::vector<std::string> lines = render_watch_frame(event, size.columns, size.rows);
  // Back to the first line of the previous frame, then each line cleared and rewritten;
  // "erase below" removes what remains of a longer previous frame.
  // The control sequences are the program's own (safe_output.hpp); the lines are data.
  if (drawn_lines_ > 0) write_control(err_, "\x1b[" + std::to_string(drawn_lines_) + "A\r");
  for (const std::string& line : lines) {
    write_control(err_, "\x1b[2K");
    err_ << line << '\n';
  }
  write_control(err_, "\x1b[J");
  err_ << std::flush;
  drawn_lines_ = lines.size();
}

void WatchDisplay::write_lines(const v1::StudyEvent& event) {
  const std::string stamp = clock_now();
  // State changes are always told: a log must show when each run ended, and why.
  for (const v1::RunProgress& run : event.runs()) {
    const auto it = states_.find(run.run_id());
    const bool known = it != states_.end();
    if (known && it->second == run.state()) continue;
    if (known || run.state() != v1::RUN_STATE_QUEUED) {
      err_ << stamp << " run " << run.name() << ": "
           << (known ? state_name(it->second) + " -> " : std::string()) << state_name(run.state());
      if (run.state() == v1::RUN_STATE_FAILED && !run.last_error().empty())
        err_ << " (" << run.last_error() << ')';
      err_ << '\n';
    }
    states_[run.run_id()] = run.state();
  }
  const auto now = std::chrono::steady_clock::now();
  const std::string counts = counts_text(event.study().counts());
  if (!summarised_ || event.final() || counts != last_counts_ ||
      now - last_summary_ >= line_interval_) {
    err_ << stamp << ' ' << render_event_summary(event) << '\n';
    last_summary_ = now;
    last_counts_ = counts;
    summarised_ = true;
  }
  err_ << std::flush;
}

int watch_study(Connection& connection, const std::string& study_id, const WatchOptions& options,
                std::ostream& err) {
  const bool terminal = options.mode == WatchOptions::Mode::Terminal ||
                        (options.mode == WatchOptions::Mode::Auto && isatty(STDERR_FILENO));
  WatchDisplay display(err, terminal, options.line_interval);
  auto backoff = options.initial_backoff;
  auto last_contact = std::chrono::steady_clock::now();

  v1::WatchStudyRequest request;
  request.set_id(study_id);
  for (;;) {
    grpc::ClientContext context;  // no deadline: a study may run for days
    std::unique_ptr<grpc::ClientReader<v1::StudyEvent>> reader =
        connection.stub().WatchStudy(&context, request);
    v1::StudyEvent event;
    while (reader->Read(&event)) {
      last_contact = std::chrono::steady_clock::now();
      backoff = options.initial_backoff;
      display.show(event);
      if (event.final()) {
        // The server ends the stream after the final event; cancelling spares waiting for it.
        context.TryCancel();
        reader->Finish();
        return outcome(event, err);
      }
    }
    grpc::Status status = reader->Finish();
    // A stream that ends without the final event (the server shut down cleanly) is as broken
    // as one that fails with UNAVAILABLE: the study goes on, so reconnect.
    if (!status.ok() && status.error_code() != grpc::StatusCode::UNAVAILABLE)
      throw RpcError(status);
    if (status.ok())
      status = grpc::Status(grpc::StatusCode::UNAVAILABLE, "the stream ended before the study");
    const auto waited = std::chrono::steady_clock::now() - last_contact;
    if (options.retry_for.count() > 0 && waited >= options.retry_for) throw RpcError(status);
    display.detach();
    err << "connection to " << connection.address() << " lost (" << status.error_message()
        << "); retrying in " << printf_string("%.1f", static_cast<double>(backoff.count()) / 1e3)
        << " s\n"
        << std::flush;
    std::this_thread::sleep_for(backoff);
    backoff = std::min(options.max_backoff, backoff * 2);
  }
}

void register_watch_options(CLI::App& app, WatchOptions& options) {
  app.add_flag_callback(
      "--plain", [&options] { options.mode = WatchOptions::Mode::Lines; },
      "Write lines, not progress bars, even on a terminal");
  app.add_option_function<double>(
         "--interval",
         [&options](double s) {
           options.line_interval = std::chrono::milliseconds(std::llround(s * 1000.0));
         },
         "Seconds between summary lines when not on a terminal (default 5)")
      ->check(CLI::NonNegativeNumber);
  app.add_option_function<double>(
         "--retry-for",
         [&options](double s) {
           options.retry_for = std::chrono::milliseconds(std::llround(s * 1000.0));
         },
         "Give up after this many seconds without reaching the server; 0: never (default 300)")
      ->check(CLI::NonNegativeNumber);
}

void register_watch_command(CLI::App& app, Commands& commands) {
  struct Args {
    std::string study_id;
    WatchOptions options;
  };
  auto args = std::make_shared<Args>();
  CLI::App* sub = app.add_subcommand(
      "watch", "Follow a study's progress until it ends (exit 0: succeeded, 1: not)");
  sub->add_option("STUDY", args->study_id, "Study id (st-...)")->required();
  register_watch_options(*sub, args->options);
  commands.push_back({sub, [args](Connection& c, std::ostream&, std::ostream& err) {
                        return watch_study(c, args->study_id, args->options, err);
                      }});
}

}  // namespace granular::client
