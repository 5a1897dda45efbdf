// The pieces of `granular watch`'s display (client/watch_command.hpp): bars, times left, run
// lines, the terminal frame and the line-mode summary.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include "client/table.hpp"
#include "client/watch_command.hpp"

namespace granular::client {
namespace {

namespace v1 = granular::v1;

v1::RunProgress running(const std::string& name, double strain, double target) {
  v1::RunProgress p;
  p.set_run_id("run-" + name);
  p.set_name(name);
  p.set_state(v1::RUN_STATE_RUNNING);
  p.set_phase("shearing");
  p.set_strain(strain);
  p.set_target_strain(target);
  p.set_q_over_p(0.4123);
  p.set_solid_fraction(0.8121);
  p.set_steps_per_second(153.4);
  p.set_seconds_left(83);
  return p;
}

TEST(ClientProgressBar, WidthAndFill) {
  EXPECT_EQ(progress_bar(0.0, 10), "[----------]");
  EXPECT_EQ(progress_bar(0.5, 10), "[#####-----]");
  EXPECT_EQ(progress_bar(1.0, 4), "[####]");
  EXPECT_EQ(progress_bar(0.5, 0), "[]");
  // Rounded down: full only when done.
  EXPECT_EQ(progress_bar(0.999, 10), "[#########-]");
}

TEST(ClientProgressBar, ClampsOutOfRangeAndNaN) {
  EXPECT_EQ(progress_bar(-0.5, 4), "[----]");
  EXPECT_EQ(progress_bar(7.0, 4), "[####]");
  EXPECT_EQ(progress_bar(std::nan(""), 4), "[----]");
  EXPECT_EQ(progress_bar(std::numeric_limits<double>::infinity(), 4), "[####]");
}

TEST(ClientProgressBar, EtaText) {
  EXPECT_EQ(format_eta(0), "--");
  EXPECT_EQ(format_eta(-3), "--");
  EXPECT_EQ(format_eta(std::nan("")), "--");
  EXPECT_EQ(format_eta(std::numeric_limits<double>::infinity()), "--");
  EXPECT_EQ(format_eta(0.2), "1s");
  EXPECT_EQ(format_eta(45), "45s");
  EXPECT_EQ(format_eta(59.5), "1m00s");
  EXPECT_EQ(format_eta(725), "12m05s");
  EXPECT_EQ(format_eta(3 * 3600 + 7 * 60 + 30), "3h07m");
  EXPECT_EQ(format_eta(2 * 86400 + 4 * 3600 + 5), "2d04h");
}

TEST(ClientProgressBar, RunFraction) {
  EXPECT_DOUBLE_EQ(run_fraction(running("a", 0.12, 0.3)), 0.4);
  EXPECT_DOUBLE_EQ(run_fraction(running("a", 0.5, 0.3)), 1.0);
  EXPECT_DOUBLE_EQ(run_fraction(running("a", 0.1, 0.0)), 0.0);
  v1::RunProgress done = running("a", 0.0, 0.3);
  done.set_state(v1::RUN_STATE_SUCCEEDED);
  EXPECT_DOUBLE_EQ(run_fraction(done), 1.0);
}

TEST(ClientProgressLine, RunningRunShowsEveryValue) {
  const std::string line = render_progress_line(running("A-S0.000-seed1", 0.12, 0.3), 16, 10);
  EXPECT_EQ(line,
            "A-S0.000-seed1    [####------]  40%  shearing     0.120/0.300  q/p 0.412  ν 0.812  "
            "   153 steps/s  ETA 1m23s");
}

TEST(ClientProgressLine, QueuedAndFailedRunsShowDashesAndTheError) {
  v1::RunProgress q;
  q.set_name("B-S0.5");
  q.set_state(v1::RUN_STATE_QUEUED);
  q.set_target_strain(0.3);
  EXPECT_EQ(render_progress_line(q, 0, 4),
            "B-S0.5  [----]   0%  queued       -/0.300      q/p -      ν -           - steps/s  "
            "ETA --");

  v1::RunProgress f = running("B", 0.2, 0.3);
  f.set_state(v1::RUN_STATE_FAILED);
  f.set_last_error("diverged");
  const std::string failed = render_progress_line(f, 0, 4);
  // Its last values stay; speed and time left are only for a running run.
  EXPECT_NE(failed.find("  failed       0.200/0.300  q/p 0.412"), std::string::npos) << failed;
  EXPECT_NE(failed.find("     - steps/s  ETA --  diverged"), std::string::npos) << failed;
  EXPECT_EQ(failed.substr(failed.size() - 10), "  diverged");
}

v1::StudyEvent event_of(int runs, int running_from) {
  v1::StudyEvent e;
  e.mutable_study()->set_id("st-1");
  e.mutable_study()->mutable_study()->set_name("demo");
  e.mutable_study()->set_state(v1::RUN_STATE_RUNNING);
  for (int i = 0; i < runs; ++i) {
    v1::RunProgress* p = e.add_runs();
    *p = running("r" + std::to_string(i), 0.1, 0.3);
    if (i < running_from) p->set_state(v1::RUN_STATE_QUEUED);
  }
  e.mutable_study()->mutable_counts()->set_queued(running_from);
  e.mutable_study()->mutable_counts()->set_running(runs - running_from);
  return e;
}

TEST(ClientWatchFrame, HeaderAndOneLinePerRunCutToTheWidth) {
  const auto lines = render_watch_frame(event_of(3, 0), 60, 24);
  ASSERT_EQ(lines.size(), 5U);
  EXPECT_EQ(lines[0], "study st-1 \"demo\"");
  EXPECT_EQ(lines[1].substr(0, 18), "RUNNING  0 queued,");
  for (const auto& l : lines)
    EXPECT_LE(display_width(l), 60U);
  // Narrow: the bar has its least width and the line's end is cut.
  EXPECT_EQ(lines[2].substr(0, 17), "r0  [###-------] ");
  EXPECT_EQ(display_width(lines[2]), 60U);
}

TEST(ClientWatchFrame, BarsTakeTheWidthTheTextLeaves) {
  const auto narrow = render_watch_frame(event_of(1, 0), 90, 24);
  const auto wide = render_watch_frame(event_of(1, 0), 300, 24);
  const std::size_t text = display_width(render_progress_line(event_of(1, 0).runs(0), 2, 0));
  // 90 columns leave 90 - text cells (between 10 and 30); 300 columns give the most, 30.
  EXPECT_EQ(display_width(narrow[2]), 90U);
  EXPECT_EQ(wide[2].substr(4, 33), "[" + std::string(10, '#') + std::string(20, '-') + "] ");
  EXPECT_EQ(display_width(wide[2]), text + 30);
}

TEST(ClientWatchFrame, TooManyRunsShowRunningFirstAndCountTheRest) {
  // 10 runs on a terminal of 7 rows: two header lines, 3 runs, the remark, a free line.
  const auto lines = render_watch_frame(event_of(10, 8), 200, 7);
  ASSERT_EQ(lines.size(), 6U);
  EXPECT_EQ(lines[2].substr(0, 3), "r0 ");  // in study order
  EXPECT_EQ(lines[3].substr(0, 3), "r8 ");  // the running runs got the room
  EXPECT_EQ(lines[4].substr(0, 3), "r9 ");
  EXPECT_EQ(lines[5], "... and 7 more runs");
}

TEST(ClientWatchFrame, LineModeSummary) {
  v1::StudyEvent e = event_of(2, 1);
  EXPECT_EQ(render_event_summary(e),
            "study st-1 RUNNING: 1 queued, 1 running, 0 succeeded, 0 failed, 0 cancelled; "
            "strain 33% of target");
}

TEST(ClientWatchDisplay, TerminalRedrawMovesUpOverThePreviousFrame) {
  std::ostringstream out;
  WatchDisplay display(out, true, std::chrono::milliseconds(0));
  display.show(event_of(2, 0));
  const std::string first = out.str();
  EXPECT_EQ(first.find("A\r"), std::string::npos);
  EXPECT_EQ(first.substr(0, 4), "\x1b[2K");
  display.show(event_of(2, 0));
  const std::string second = out.str().substr(first.size());
  EXPECT_EQ(second.substr(0, 5), "\x1b[4A\r");  // two header lines and two runs
  display.detach();
  display.show(event_of(2, 0));
  EXPECT_EQ(out.str().substr(first.size() + second.size(), 4), "\x1b[2K");
}

TEST(ClientWatchDisplay, LinesModeTellsStateChangesAndLimitsSummaries) {
  std::ostringstream out;
  WatchDisplay display(out, false, std::chrono::hours(1));
  v1::StudyEvent e = event_of(2, 1);
  display.show(e);
  display.show(e);  // same counts, within the interval: nothing new
  v1::StudyEvent later = e;
  later.mutable_runs(0)->set_state(v1::RUN_STATE_RUNNING);
  later.mutable_study()->mutable_counts()->set_queued(0);
  later.mutable_study()->mutable_counts()->set_running(2);
  display.show(later);
  std::istringstream in(out.str());
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);)
    lines.push_back(l.substr(20));  // without the time
  ASSERT_EQ(lines.size(), 4U) << out.str();
  EXPECT_EQ(lines[0], "run r1: RUNNING");
  EXPECT_EQ(lines[1].substr(0, 19), "study st-1 RUNNING:");
  EXPECT_EQ(lines[2], "run r0: QUEUED -> RUNNING");
  EXPECT_EQ(lines[3].substr(0, 30), "study st-1 RUNNING: 0 queued, ");
}

}  // namespace
}  // namespace granular::client
