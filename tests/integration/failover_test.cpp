// Crashes: a worker killed mid-run (its run resumes elsewhere from its checkpoint) and the
// server killed mid-study and restarted on the same data and port (nothing lost, nothing
// duplicated).
#include <gtest/gtest.h>
#include <algorithm>

#include <signal.h>

#include <cmath>
#include <regex>
#include <set>
#include <thread>

#include "tests/integration/support/harness.hpp"

namespace granular::integration {
namespace {

class FailoverTest : public ServiceTest {
 protected:
  // Steps strictly increasing (no duplicate, no going back), strain growing, up to the target.
  void expect_clean_series(const std::string& run_id, double target) {
    SCOPED_TRACE("series of " + run_id);
    const std::vector<v1::MetricRow> rows = series(run_id);
    ASSERT_FALSE(rows.empty());
    for (std::size_t i = 1; i < rows.size(); ++i) {
      EXPECT_GT(rows[i].step(), rows[i - 1].step()) << "row " << i;
      EXPECT_GT(rows[i].strain(), rows[i - 1].strain()) << "row " << i;
    }
    EXPECT_NEAR(rows.back().strain(), target, 0.006);
    // Every output interval once: target / output_every rows (give or take the first).
    const double expected = target / 0.005;
    EXPECT_GE(double(rows.size()), expected - 1.5);
    EXPECT_LE(double(rows.size()), expected + 1.5);
  }

  int checkpoints_of(const std::string& run_id) {
    return int(query_db(server().db_path(), "SELECT 1 FROM artifacts WHERE run_id = '" + run_id +
                                                "' AND kind = 'checkpoint'")
                   .size());
  }
};

TEST_F(FailoverTest, KilledWorkersRunResumesFromItsCheckpointOnAnother) {
  ServerOptions options;
  options.lease_seconds = 3;
  options.heartbeat_seconds = 1;
  ASSERT_NO_FATAL_FAILURE(start_server(options));
  Process& first = start_worker("w1");
  const double target = 0.2;
  const v1::SubmitStudyResponse submitted =
      submit(tiny_study("resume", "[0.0]", target, 0.02), "resume-1");
  ASSERT_EQ(submitted.runs_size(), 1);
  const std::string run_id = submitted.runs(0).id();

  // w1 alone has it, and has uploaded a checkpoint of its shear: kill it there.
  double strain_at_kill = 0.0;
  ASSERT_TRUE(eventually(
      [&] {
        const v1::RunRecord r = get_run(run_id);
        strain_at_kill = r.progress_strain();
        return r.state() == v1::RUN_STATE_RUNNING && r.lease_owner() == "w1" &&
               r.progress_strain() >= 0.05 && checkpoints_of(run_id) == 1;
      },
      180s, 100ms))
      << get_run(run_id).ShortDebugString();
  ASSERT_LT(strain_at_kill, target) << "the run ended before it could be killed";
  first.kill9();
  // Between the last look and the kill, w1 may have reported further and uploaded one more
  // checkpoint (its rows reach the server before the checkpoint they precede): the bound on
  // where w2 may resume is w1's progress as the server last heard it.
  strain_at_kill = std::max(strain_at_kill, get_run(run_id).progress_strain());
  // The second worker sweeps on two threads: a checkpoint carries no thread count, and a run
  // resumed on another count goes on (within the solver tolerance of the first one's path).
  Process& second = start_worker("w2", {"--threads", "2"});

  const v1::StudyRecord study = wait_study_ended(submitted.study().id(), 180s);
  EXPECT_EQ(study.state(), v1::RUN_STATE_SUCCEEDED);
  const v1::RunRecord run = get_run(run_id);
  EXPECT_EQ(run.state(), v1::RUN_STATE_SUCCEEDED);
  EXPECT_EQ(run.attempts(), 2);
  EXPECT_NE(server().log().find("lease of worker w1 expired"), std::string::npos);

  // w2 resumed from a checkpoint taken during the shear: it never compressed the sample. It logs
  // "completed" once CompleteRun has returned, which may be just after the store ended the study.
  const std::string done_line = run_id + " (A-S0.000-seed1): completed";
  EXPECT_TRUE(
      eventually([&] { return second.output().find(done_line) != std::string::npos; }, 15s));
  const std::string log = second.output();
  EXPECT_NE(log.find(run_id + " (A-S0.000-seed1): leased, attempt 2, resuming"), std::string::npos)
      << log;
  EXPECT_NE(log.find("1 slot(s) of 2 thread(s)"), std::string::npos) << log;
  std::smatch m;
  const std::regex resumed(run_id + R"( \(A-S0\.000-seed1\): resumed at strain ([0-9.]+))");
  ASSERT_TRUE(std::regex_search(log, m, resumed)) << log;
  const double resumed_at = std::stod(m[1]);
  EXPECT_GT(resumed_at, 0.0);
  EXPECT_LE(resumed_at, strain_at_kill + 1e-9);
  EXPECT_EQ(log.find("compressed in"), std::string::npos) << log;
  EXPECT_NE(log.find(done_line), std::string::npos) << log;

  expect_clean_series(run_id, target);
  const v1::GetResultsResponse results = this->results(submitted.study().id());
  ASSERT_EQ(results.results_size(), 1);
  EXPECT_TRUE(std::isfinite(results.results(0).q_over_p().mean()));
  EXPECT_GT(results.results(0).q_over_p().mean(), 0.0);
  EXPECT_GT(results.results(0).rows(), 0);
}

// The server dies with both runs in flight and stays down longer than a lease; restarted on the
// same data and port, it renews the leases of the runs in flight, the workers reconnect and
// carry on, and the study ends with each run computed once.
TEST_F(FailoverTest, ServerKilledAndRestartedMidStudyLosesNothing) {
  ServerOptions options;
  options.lease_seconds = 8;
  options.heartbeat_seconds = 1;
  ASSERT_NO_FATAL_FAILURE(start_server(options));
  start_worker("w1");
  start_worker("w2");
  const double target = 0.15;
  const v1::SubmitStudyResponse submitted =
      submit(tiny_study("restart", "[0.0, 0.5]", target, 0.02), "restart-1");
  ASSERT_EQ(submitted.runs_size(), 2);
  const std::string study_id = submitted.study().id();

  // Both runs leased, and rows of at least one in the store.
  ASSERT_TRUE(eventually(
      [&] {
        const v1::StudyRecord s = get_study(study_id);
        return s.counts().running() == 2 &&
               !query_db(server().db_path(), "SELECT 1 FROM metrics LIMIT 1").empty();
      },
      180s, 100ms))
      << get_study(study_id).ShortDebugString();
  // A client watching the study through the restart.
  Process watch("watch", {GRANULAR_CLIENT_BIN, "--server", server().address(), "watch", study_id},
                dir());
  const std::string port_before = server().address();
  server().kill9();
  const auto killed_at = std::chrono::steady_clock::now();
  // Both workers notice...
  EXPECT_TRUE(eventually(
      [&] {
        return worker("w1").output().find("unavailable") != std::string::npos &&
               worker("w2").output().find("unavailable") != std::string::npos;
      },
      30s));
  // ...and the server stays down beyond a lease: only time passing is waited for here.
  std::this_thread::sleep_until(
      killed_at + std::chrono::milliseconds(std::llround(options.lease_seconds * 1000 + 1000)));
  ASSERT_NO_FATAL_FAILURE(server().start());
  EXPECT_EQ(server().address(), port_before);
  EXPECT_NE(server().log().find("renewed the leases of 2 run(s)"), std::string::npos)
      << server().log();

  const v1::StudyRecord study = wait_study_ended(study_id, 240s);
  EXPECT_EQ(study.state(), v1::RUN_STATE_SUCCEEDED);
  EXPECT_EQ(study.counts().succeeded(), 2);
  const std::vector<v1::RunRecord> runs = list_runs(study_id);
  ASSERT_EQ(runs.size(), 2u);
  // A worker logs "completed" once CompleteRun has returned, which may be just after the store
  // ended the study.
  EXPECT_TRUE(eventually(
      [&] { return count_of(worker("w1").output() + worker("w2").output(), "): completed") >= 2; },
      15s));
  std::string workers_log = worker("w1").output() + worker("w2").output();
  for (const v1::RunRecord& r : runs) {
    SCOPED_TRACE(r.ShortDebugString());
    EXPECT_EQ(r.state(), v1::RUN_STATE_SUCCEEDED);
    // The lease survived the restart: never requeued, never run again.
    EXPECT_EQ(r.attempts(), 1);
    EXPECT_EQ(count_of(workers_log, r.id() + " (" + r.name() + "): leased"), 1);
    EXPECT_EQ(count_of(workers_log, r.id() + " (" + r.name() + "): completed"), 1);
    EXPECT_EQ(count_of(server().log(), "run " + r.id() + " completed by"), 1);
    expect_clean_series(r.id(), target);
  }
  EXPECT_EQ(workers_log.find("lease lost"), std::string::npos) << workers_log;
  const v1::GetResultsResponse results = this->results(study_id);
  EXPECT_EQ(results.results_size(), 2);
  EXPECT_EQ(results.pending_size(), 0);
  EXPECT_EQ(query_db(server().db_path(), "SELECT count(*) FROM results")[0][0], "2");
  // The watch reconnected and saw the study succeed.
  EXPECT_EQ(watch.wait_exit(60s), std::optional<int>(0)) << watch.output();
  EXPECT_NE(watch.output().find("SUCCEEDED"), std::string::npos) << watch.output();
}

// SIGTERM: the worker checkpoints where it is, hands the run back (FailRun: queued again, not
// waiting for its lease to expire) and exits; another worker resumes from that checkpoint.
TEST_F(FailoverTest, StoppedWorkerHandsItsRunBackAtItsCheckpoint) {
  ServerOptions options;
  options.lease_seconds = 60;  // the hand-back, not an expiry, requeues the run
  options.heartbeat_seconds = 1;
  ASSERT_NO_FATAL_FAILURE(start_server(options));
  Process& first = start_worker("w1");
  const double target = 0.2;
  const v1::SubmitStudyResponse submitted =
      submit(tiny_study("stop", "[0.0]", target, 0.05), "stop-1");
  ASSERT_EQ(submitted.runs_size(), 1);
  const std::string run_id = submitted.runs(0).id();
  ASSERT_TRUE(eventually(
      [&] {
        const v1::RunRecord r = get_run(run_id);
        return r.state() == v1::RUN_STATE_RUNNING && r.progress_strain() >= 0.07;
      },
      180s, 100ms))
      << get_run(run_id).ShortDebugString();

  first.signal(SIGTERM);
  EXPECT_EQ(first.wait_exit(30s), std::optional<int>(130)) << first.output();
  const v1::RunRecord handed_back = get_run(run_id);
  EXPECT_EQ(handed_back.state(), v1::RUN_STATE_QUEUED) << handed_back.ShortDebugString();
  EXPECT_EQ(handed_back.attempts(), 1);
  std::smatch m;
  const std::regex stopped(R"(stopped; the run resumes from its checkpoint at strain ([0-9.]+))");
  ASSERT_TRUE(std::regex_search(handed_back.last_error(), m, stopped)) << handed_back.last_error();
  const double stopped_at = std::stod(m[1]);
  EXPECT_GE(stopped_at, 0.07);
  EXPECT_LT(stopped_at, target);
  EXPECT_NE(first.output().find("worker w1 stopped"), std::string::npos) << first.output();

  Process& second = start_worker("w2");
  const v1::StudyRecord study = wait_study_ended(submitted.study().id(), 180s);
  EXPECT_EQ(study.state(), v1::RUN_STATE_SUCCEEDED);
  EXPECT_EQ(get_run(run_id).attempts(), 2);
  const std::string log = second.output();
  const std::regex resumed(run_id + R"( \(A-S0\.000-seed1\): resumed at strain ([0-9.]+))");
  ASSERT_TRUE(std::regex_search(log, m, resumed)) << log;
  // Where the first worker stopped, not at an earlier periodic checkpoint.
  EXPECT_NEAR(std::stod(m[1]), stopped_at, 1e-3);
  EXPECT_EQ(log.find("compressed in"), std::string::npos) << log;
  expect_clean_series(run_id, target);
}

}  // namespace
}  // namespace granular::integration
