// `granular watch STUDY`: follows a study's WatchStudy stream until the study ends. On a
// terminal it redraws one progress bar per run; otherwise (a log, a pipe) it writes a line per
// event, at most one every few seconds, plus a line whenever a run changes state. A broken
// stream (UNAVAILABLE: the server restarts) is reopened with backoff.
#pragma once

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstddef>
#include <iosfwd>
#include <map>
#include <string>
#include <vector>

#include "client/command.hpp"
#include "client/connection.hpp"
#include "granular/v1/service.pb.h"

namespace granular::client {

struct WatchOptions {
  enum class Mode { Auto, Terminal, Lines };
  Mode mode = Mode::Auto;                         // Auto: Terminal when stderr is a terminal
  std::chrono::milliseconds line_interval{5000};  // Lines mode: least time between summaries
  std::chrono::milliseconds initial_backoff{500};
  std::chrono::milliseconds max_backoff{10000};
  // Gives up (exit 3) when the server stays unreachable this long; 0: never.
  std::chrono::milliseconds retry_for{300000};
};

// Watches until the study's final event and returns the exit code: 0 when the study
// succeeded, 1 when a run failed or was cancelled (or the study ended otherwise). Progress goes
// to `err`. Throws RpcError for errors other than a broken stream (NOT_FOUND: no such study),
// and for UNAVAILABLE once `retry_for` has passed.
int watch_study(Connection& connection, const std::string& study_id, const WatchOptions& options,
                std::ostream& err);

// The pieces of the display, separate so that they can be checked without a terminal.

// "[#########---------------]": `width` cells between the brackets, the filled share
// `fraction` clamped to [0, 1] (NaN: empty), rounded down so that a bar is full only at 1.
std::string progress_bar(double fraction, std::size_t width);

// Time left: "45s", "12m05s", "3h07m", "2d04h"; "--" when unknown (0, negative, not finite).
std::string format_eta(double seconds);

// The share of a run's target strain reached, in [0, 1]; 1 for a succeeded run.
double run_fraction(const granular::v1::RunProgress& run);

// One run's line: name (padded to `name_width`), bar, percent, state (the phase while
// running), strain/target, q/p, ν, steps/s, ETA, and a failed run's error. Values not
// reported yet show "-".
std::string render_progress_line(const granular::v1::RunProgress& run, std::size_t name_width,
                                 std::size_t bar_width);

// The lines of one terminal redraw: the study's id and name, its state and counts, then a
// line per run, every line cut to `columns`; the bars take the width the text leaves (10 to
// 30 cells). When the runs do not fit in `rows` - 3 lines, running runs are shown first and
// a last line says how many are not shown.
std::vector<std::string> render_watch_frame(const granular::v1::StudyEvent& event,
                                            std::size_t columns, std::size_t rows);

// Lines mode's summary of an event (without the time stamp): study, state, counts and the
// overall share of strain done.
std::string render_event_summary(const granular::v1::StudyEvent& event);

// Draws the events of one watch on `err`, as a terminal redraw or as lines.
class WatchDisplay {
 public:
  WatchDisplay(std::ostream& err, bool terminal, std::chrono::milliseconds line_interval);

  void show(const granular::v1::StudyEvent& event);
  // Something else was written (a reconnect notice): the next redraw starts below it.
  void detach() { drawn_lines_ = 0; }

 private:
  void redraw(const granular::v1::StudyEvent& event);
  void write_lines(const granular::v1::StudyEvent& event);

  std::ostream& err_;
  bool terminal_;
  std::chrono::milliseconds line_interval_;
  std::size_t drawn_lines_ = 0;
  std::map<std::string, granular::v1::RunState> states_;  // by run id, as last shown
  std::string last_counts_;
  std::chrono::steady_clock::time_point last_summary_{};
  bool summarised_ = false;
};

void register_watch_options(CLI::App& app, WatchOptions& options);
void register_watch_command(CLI::App& app, Commands& commands);

}  // namespace granular::client
