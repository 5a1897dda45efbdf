// The run queue of the store (db/store.hpp): claims, leases, heartbeats, expiry, retries,
// cancellation, and claims racing from many connections and processes on one file.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "db/errors.hpp"
#include "db/store.hpp"
#include "tests/support/refusal.hpp"

namespace granular::db {
namespace {

namespace fs = std::filesystem;
using granular::testing::refusal;

constexpr std::int64_t kLease = 10'000;

NewStudy make_study(const std::string& name, int runs, std::uint64_t first_hash,
                    int max_attempts = 3) {
  NewStudy s;
  s.name = name;
  s.study_json = "{\"name\":\"" + name + "\"}";
  s.max_attempts = max_attempts;
  for (int i = 0; i < runs; ++i) {
    char hash[65];
    std::snprintf(hash, sizeof hash, "%064llx",
                  static_cast<unsigned long long>(first_hash + static_cast<std::uint64_t>(i)));
    s.runs.push_back({0.5, static_cast<std::uint64_t>(i + 1), name + "-" + std::to_string(i), hash,
                      "granular-run/1\nshape_case=A\n"});
  }
  return s;
}

RunResult make_result() {
  RunResult r;
  r.q_over_p = {0.4, 0.01};
  r.rows = 10;
  r.result_json = "{}";
  return r;
}

class QueueTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device rd;
    dir_ = fs::temp_directory_path() /
           ("granular-db-queue-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
    fs::create_directories(dir_);
    store_ = std::make_unique<Store>(file());
  }
  void TearDown() override {
    store_.reset();
    fs::remove_all(dir_);
  }
  fs::path file() const { return dir_ / "store.db"; }
  Store& store() { return *store_; }

  fs::path dir_;
  std::unique_ptr<Store> store_;
};

TEST_F(QueueTest, ClaimTakesTheOldestQueuedRunFirst) {
  const auto newer = store().submit_study(make_study("newer", 2, 100), 20);
  const auto older = store().submit_study(make_study("older", 2, 200), 10);
  std::vector<std::string> order;
  while (const auto lease = store().claim_run("w", kLease, 30))
    order.push_back(lease->run_id);
  const std::vector<std::string> expected = {older.run_ids[0], older.run_ids[1], newer.run_ids[0],
                                             newer.run_ids[1]};
  EXPECT_EQ(order, expected);
}

TEST_F(QueueTest, AClaimLeasesTheRunAndHandsOutWhatTheWorkerNeeds) {
  const NewStudy s = make_study("lease", 1, 300, 5);
  const auto out = store().submit_study(s, 10);
  EXPECT_FALSE(store().claim_run("w1", kLease, 20)->has_checkpoint());
  // Taken already: nothing else to claim.
  EXPECT_FALSE(store().claim_run("w2", kLease, 21));
  const auto run = store().get_run(out.run_ids[0]);
  EXPECT_EQ(run->state, RunState::Running);
  EXPECT_EQ(run->attempts, 1);
  EXPECT_EQ(run->lease_owner, "w1");
  EXPECT_EQ(run->lease_expires_at, 20 + kLease);
  EXPECT_EQ(run->last_heartbeat_at, 20);
  EXPECT_EQ(run->started_at, 20);

  // The lease itself, on a second run.
  const auto out2 = store().submit_study(make_study("lease2", 1, 301, 5), 30);
  const auto lease = store().claim_run("w1", kLease, 40);
  ASSERT_TRUE(lease);
  EXPECT_EQ(lease->run_id, out2.run_ids[0]);
  EXPECT_EQ(lease->study_id, out2.study_id);
  EXPECT_EQ(lease->study_json, "{\"name\":\"lease2\"}");
  EXPECT_EQ(lease->name, "lease2-0");
  EXPECT_EQ(lease->params_text, "granular-run/1\nshape_case=A\n");
  EXPECT_EQ(lease->seed, 1u);
  EXPECT_EQ(lease->size_span, 0.5);
  EXPECT_EQ(lease->attempt, 1);
  EXPECT_EQ(lease->max_attempts, 5);
  EXPECT_EQ(lease->lease_expires_at, 40 + kLease);
}

TEST_F(QueueTest, AClaimOnAnEmptyQueueReturnsNothing) {
  EXPECT_FALSE(store().claim_run("w", kLease, 1));
}

// The metrics' gauges (server/metrics.hpp): an idle worker that keeps polling is heard from,
// expired leases are counted once, and the queue, lease and artifact numbers are the store's.
TEST_F(QueueTest, GaugesCountWhatTheStoreHolds) {
  store().register_worker("idle", "h", 1, 1000);
  EXPECT_FALSE(store().claim_run("idle", kLease, 50'000));  // an empty queue
  EXPECT_EQ(store().list_workers()[0].last_seen, 50'000) << "a poll with no work is heard";
  EXPECT_EQ(store().gauges(50'000, 0, 1000).workers_seen, 1);
  EXPECT_EQ(store().gauges(60'000, 0, 1000).workers_seen, 0);

  const auto out = store().submit_study(make_study("gauges", 3, 700), 60'000);
  ASSERT_TRUE(store().claim_run("w", 1000, 60'000));
  StoreGauges g = store().gauges(60'000, 500, 30'000);
  EXPECT_EQ(g.studies_running, 1);
  EXPECT_EQ(g.runs.queued, 2);
  EXPECT_EQ(g.runs.running, 1);
  EXPECT_EQ(g.claimable, 2);
  EXPECT_EQ(g.leases_expiring, 0) << "ends at 61 000, after 60 000 + 500";
  EXPECT_EQ(store().gauges(60'000, 1500, 30'000).leases_expiring, 1);
  EXPECT_EQ(g.workers_known, 1) << "w claimed without registering: only idle is known";
  store().put_artifact(out.run_ids[0], "archive", "/x", 1234, std::string(64, 'a'), 60'000);
  g = store().gauges(60'000, 0, 30'000);
  EXPECT_EQ(g.artifacts, 1);
  EXPECT_EQ(g.artifact_bytes, 1234);

  EXPECT_EQ(store().leases_expired_total(), 0);
  EXPECT_EQ(store().expire_leases(61'000), 1);
  EXPECT_EQ(store().expire_leases(62'000), 0);
  EXPECT_EQ(store().leases_expired_total(), 1);
}

TEST_F(QueueTest, BadLeaseArgumentsAreRefusedNamingThem) {
  EXPECT_NE(refusal([&] { store().claim_run("w", 0, 1); }).find("lease_ms"), std::string::npos);
  EXPECT_NE(refusal([&] { store().claim_run("", kLease, 1); }).find("worker_id"),
            std::string::npos);
  store().submit_study(make_study("s", 1, 400), 1);
  const auto lease = store().claim_run("w", kLease, 2);
  EXPECT_NE(refusal([&] { store().heartbeat(lease->run_id, "w", -5, 0.0, 3); }).find("-5"),
            std::string::npos);
  EXPECT_NE(refusal([&] {
              store().heartbeat(lease->run_id, "w", kLease, std::nan(""), 3);
            }).find("progress_strain"),
            std::string::npos);
}

TEST_F(QueueTest, HeartbeatExtendsTheLeaseAndRecordsProgress) {
  const auto out = store().submit_study(make_study("hb", 1, 500), 0);
  const auto lease = store().claim_run("w1", 1000, 0);
  const auto reply = store().heartbeat(lease->run_id, "w1", 1000, 0.25, 900);
  EXPECT_TRUE(reply.lease_ok);
  EXPECT_FALSE(reply.cancel);
  EXPECT_EQ(reply.lease_expires_at, 1900);
  // Past the first expiry, inside the extended one.
  EXPECT_EQ(store().expire_leases(1500), 0);
  const auto run = store().get_run(out.run_ids[0]);
  EXPECT_EQ(run->state, RunState::Running);
  EXPECT_EQ(run->lease_expires_at, 1900);
  EXPECT_EQ(run->last_heartbeat_at, 900);
  EXPECT_EQ(run->progress_strain, 0.25);
  EXPECT_FALSE(store().claim_run("w2", 1000, 1500));
}

TEST_F(QueueTest, ARestartedServerExtendsEveryRunningLeaseExpiredOrNot) {
  const auto out = store().submit_study(make_study("restart", 3, 550), 0);
  store().claim_run("w1", 1000, 0);     // expires at 1000
  store().claim_run("w2", 100'000, 0);  // expires at 100 000, later than the grace
  // The server was down from 500 to 5000.
  EXPECT_EQ(store().extend_running_leases(2000, 5000), 2);
  EXPECT_EQ(store().get_run(out.run_ids[0])->lease_expires_at, 7000);
  EXPECT_EQ(store().get_run(out.run_ids[1])->lease_expires_at, 100'000);
  EXPECT_EQ(store().get_run(out.run_ids[2])->lease_expires_at, std::nullopt);
  EXPECT_TRUE(store().heartbeat(out.run_ids[0], "w1", 1000, 0.1, 6000).lease_ok);
  EXPECT_EQ(store().expire_leases(8000), 1);  // w1 renewed to 7000 only
}

TEST_F(QueueTest, AnExpiredLeaseIsRequeuedAndTheOldOwnerIsRefused) {
  const auto out = store().submit_study(make_study("expiry", 1, 600), 0);
  const std::string run = out.run_ids[0];
  ASSERT_TRUE(store().claim_run("old", 1000, 0));
  EXPECT_EQ(store().expire_leases(999), 0);
  EXPECT_EQ(store().expire_leases(1000), 1);
  EXPECT_EQ(store().get_run(run)->state, RunState::Queued);
  EXPECT_FALSE(store().get_run(run)->lease_owner);

  const auto again = store().claim_run("new", 1000, 1100);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->run_id, run);
  EXPECT_EQ(again->attempt, 2);
  EXPECT_EQ(store().get_run(run)->started_at, 0);  // the first start is kept

  const auto hb = store().heartbeat(run, "old", 1000, 0.5, 1200);
  EXPECT_FALSE(hb.lease_ok);
  EXPECT_FALSE(hb.cancel);
  const MetricRow rows[] = {MetricRow{}};
  EXPECT_THROW(store().append_metrics(run, "old", rows, 1200), LeaseLost);
  EXPECT_THROW(store().complete_run(run, "old", make_result(), 1200), LeaseLost);
  EXPECT_THROW(store().fail_run(run, "old", "late", 1200), LeaseLost);
  EXPECT_THROW(store().run_cancelled(run, "old", 1200), LeaseLost);
  try {
    store().complete_run(run, "old", make_result(), 1200);
  } catch (const LeaseLost& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("new"), std::string::npos) << what;
    EXPECT_NE(what.find("old"), std::string::npos) << what;
  }
  // The refusals changed nothing: the new owner goes on.
  EXPECT_TRUE(store().series(run).empty());
  EXPECT_TRUE(store().heartbeat(run, "new", 1000, 0.5, 1300).lease_ok);
  store().complete_run(run, "new", make_result(), 1400);
  EXPECT_EQ(store().get_run(run)->state, RunState::Succeeded);
}

TEST_F(QueueTest, AHeartbeatAfterExpiryLosesTheLeaseEvenWhenNobodyClaimedTheRun) {
  const auto out = store().submit_study(make_study("late", 1, 700), 0);
  const auto lease = store().claim_run("w", 1000, 0);
  EXPECT_FALSE(store().heartbeat(lease->run_id, "w", 1000, 0.1, 1000).lease_ok);
  EXPECT_EQ(store().get_run(out.run_ids[0])->state, RunState::Queued);
  const MetricRow rows[] = {MetricRow{}};
  EXPECT_THROW(store().append_metrics(lease->run_id, "w", rows, 1000), LeaseLost);
}

TEST_F(QueueTest, AfterItsLastAttemptAnExpiredRunFailsWithItsLastError) {
  const auto out = store().submit_study(make_study("twice", 1, 800, 2), 0);
  const std::string run = out.run_ids[0];
  store().claim_run("w1", 1000, 0);
  EXPECT_EQ(store().fail_run(run, "w1", "solver diverged", 10), RunState::Queued);
  EXPECT_EQ(store().get_run(run)->last_error, "solver diverged");
  EXPECT_FALSE(store().get_run(run)->finished_at);
  const auto second = store().claim_run("w2", 1000, 20);
  EXPECT_EQ(second->attempt, 2);
  // The second worker vanishes; no attempt is left.
  EXPECT_EQ(store().expire_leases(2000), 1);
  const auto failed = store().get_run(run);
  EXPECT_EQ(failed->state, RunState::Failed);
  EXPECT_EQ(failed->attempts, 2);
  EXPECT_EQ(failed->last_error, "lease expired after 2 attempts: solver diverged");
  EXPECT_EQ(failed->finished_at, 2000);
  EXPECT_FALSE(store().claim_run("w3", 1000, 2100));

  const auto lost = store().submit_study(make_study("lost", 1, 810, 1), 3000);
  store().claim_run("w1", 1000, 3000);
  // Expired by the next claim, not only by expire_leases.
  EXPECT_FALSE(store().claim_run("w2", 1000, 5000));
  EXPECT_EQ(store().get_run(lost.run_ids[0])->state, RunState::Failed);
  EXPECT_EQ(store().get_run(lost.run_ids[0])->last_error,
            "lease expired after 1 attempts: worker lost");
}

TEST_F(QueueTest, FailRunRequeuesUntilTheLastAttempt) {
  const auto out = store().submit_study(make_study("fail", 1, 900, 3), 0);
  for (int attempt = 1; attempt <= 3; ++attempt) {
    const auto lease = store().claim_run("w", kLease, attempt * 100);
    ASSERT_TRUE(lease) << attempt;
    EXPECT_EQ(lease->attempt, attempt);
    const RunState s =
        store().fail_run(lease->run_id, "w", "error " + std::to_string(attempt), attempt * 100 + 1);
    EXPECT_EQ(s, attempt < 3 ? RunState::Queued : RunState::Failed) << attempt;
  }
  const auto run = store().get_run(out.run_ids[0]);
  EXPECT_EQ(run->state, RunState::Failed);
  EXPECT_EQ(run->last_error, "error 3");
  EXPECT_EQ(run->finished_at, 301);
  EXPECT_FALSE(store().claim_run("w", kLease, 400));
  EXPECT_NE(refusal([&] { store().fail_run(run->id, "w", "", 1); }).find("error"),
            std::string::npos);
}

TEST_F(QueueTest, CompleteRunStoresTheResultAndEndsTheLease) {
  const auto out = store().submit_study(make_study("done", 1, 1000), 0);
  const auto lease = store().claim_run("w", kLease, 10);
  RunResult r = make_result();
  r.coordination = {3.8, 0.2};
  r.result_json = R"({"compression":{"steps":100}})";
  store().complete_run(lease->run_id, "w", r, 20);
  const auto run = store().get_run(out.run_ids[0]);
  EXPECT_EQ(run->state, RunState::Succeeded);
  EXPECT_EQ(run->finished_at, 20);
  EXPECT_FALSE(run->lease_owner);
  const auto stored = store().result(run->id);
  ASSERT_TRUE(stored);
  EXPECT_EQ(stored->coordination.mean, 3.8);
  EXPECT_EQ(stored->coordination.std, 0.2);
  EXPECT_EQ(stored->result_json, r.result_json);
  // A second completion (a retried RPC) is refused: the lease is over.
  EXPECT_THROW(store().complete_run(lease->run_id, "w", r, 30), LeaseLost);
}

TEST_F(QueueTest, CancelEndsQueuedRunsAtOnceAndRunningOnesAtTheirHeartbeat) {
  const auto out = store().submit_study(make_study("cancel", 4, 1100), 0);
  const auto a = store().claim_run("wa", kLease, 10);
  const auto b = store().claim_run("wb", kLease, 10);
  EXPECT_EQ(store().cancel_study(out.study_id, 20), 2);
  EXPECT_EQ(store().get_run(out.run_ids[2])->state, RunState::Cancelled);
  EXPECT_EQ(store().get_run(out.run_ids[2])->finished_at, 20);
  EXPECT_EQ(store().get_run(out.run_ids[3])->state, RunState::Cancelled);
  EXPECT_EQ(store().get_run(a->run_id)->state, RunState::Running);
  EXPECT_FALSE(store().claim_run("wc", kLease, 25));

  const auto reply = store().heartbeat(a->run_id, "wa", kLease, 0.3, 30);
  EXPECT_TRUE(reply.cancel);
  EXPECT_FALSE(reply.lease_ok);
  EXPECT_EQ(store().get_run(a->run_id)->state, RunState::Cancelled);
  EXPECT_EQ(store().get_run(a->run_id)->progress_strain, 0.3);
  // A later report of the same worker only confirms it.
  EXPECT_FALSE(store().run_cancelled(a->run_id, "wa", 31));

  // The other worker reports before its next heartbeat.
  EXPECT_TRUE(store().run_cancelled(b->run_id, "wb", 40));
  EXPECT_EQ(store().get_run(b->run_id)->state, RunState::Cancelled);
  const auto s = store().get_study(out.study_id)->summary;
  EXPECT_EQ(s.state, StudyState::Cancelled);
  EXPECT_EQ(s.runs, (RunCounts{0, 0, 0, 0, 4}));
  // Cancelling again is harmless.
  EXPECT_EQ(store().cancel_study(out.study_id, 50), 0);
}

TEST_F(QueueTest, ARunReportedCancelledOutsideACancelledStudyIsAConflict) {
  store().submit_study(make_study("live", 1, 1200), 0);
  const auto lease = store().claim_run("w", kLease, 10);
  EXPECT_THROW(store().run_cancelled(lease->run_id, "w", 20), Conflict);
  EXPECT_EQ(store().get_run(lease->run_id)->state, RunState::Running);
}

TEST_F(QueueTest, ALeaseExpiringInACancelledStudyCancelsTheRun) {
  const auto out = store().submit_study(make_study("gone", 1, 1300), 0);
  store().claim_run("w", 1000, 0);
  store().cancel_study(out.study_id, 10);
  EXPECT_EQ(store().expire_leases(1000), 1);
  EXPECT_EQ(store().get_run(out.run_ids[0])->state, RunState::Cancelled);
}

TEST_F(QueueTest, ARetriedRunResumesFromItsCheckpoint) {
  const auto out = store().submit_study(make_study("resume", 1, 1400), 0);
  const auto first = store().claim_run("w1", 1000, 0);
  EXPECT_FALSE(first->has_checkpoint());
  store().put_artifact(first->run_id, "checkpoint", "/ck/run.bin", 4096, std::string(64, 'f'), 500);
  const auto second = store().claim_run("w2", 1000, 1500);
  ASSERT_TRUE(second);
  EXPECT_EQ(second->attempt, 2);
  ASSERT_TRUE(second->has_checkpoint());
  EXPECT_EQ(second->checkpoint->path, "/ck/run.bin");
  EXPECT_EQ(second->checkpoint->size, 4096);
}

// Every thread has its own Store, so its own SQLite connection: the claims race through
// SQLite's file lock, not through a mutex of ours.
TEST_F(QueueTest, TwentyConnectionsClaimEachOfAHundredRunsExactlyOnce) {
  const auto out = store().submit_study(make_study("race", 100, 10'000), 0);
  std::mutex mutex;
  std::vector<std::string> claimed;
  std::vector<std::string> errors;
  std::atomic<bool> go{false};
  std::vector<std::thread> threads;
  for (int t = 0; t < 20; ++t) {
    threads.emplace_back([&, t] {
      try {
        Store mine(file());
        const std::string worker = "w" + std::to_string(t);
        while (!go)
          std::this_thread::yield();
        while (const auto lease = mine.claim_run(worker, 60'000, 10)) {
          {
            std::lock_guard lock(mutex);
            claimed.push_back(lease->run_id);
          }
          // Writes between claims, so that the claims contend with other writers too.
          if (!mine.heartbeat(lease->run_id, worker, 60'000, 0.5, 11).lease_ok) {
            throw std::runtime_error("lost a fresh lease on " + lease->run_id);
          }
          const MetricRow rows[] = {MetricRow{}, MetricRow{1}};
          mine.append_metrics(lease->run_id, worker, rows, 12);
          mine.complete_run(lease->run_id, worker, make_result(), 13);
        }
      } catch (const std::exception& e) {
        std::lock_guard lock(mutex);
        errors.push_back(e.what());
      }
    });
  }
  go = true;
  for (auto& t : threads)
    t.join();
  for (const auto& e : errors)
    ADD_FAILURE() << e;
  EXPECT_EQ(claimed.size(), 100u);
  const std::set<std::string> distinct(claimed.begin(), claimed.end());
  EXPECT_EQ(distinct.size(), claimed.size()) << "a run was claimed twice";
  EXPECT_EQ(distinct, std::set<std::string>(out.run_ids.begin(), out.run_ids.end()));
  EXPECT_EQ(store().get_study(out.study_id)->summary.runs, (RunCounts{0, 0, 100, 0, 0}));
  for (const auto& id : out.run_ids)
    EXPECT_EQ(store().get_run(id)->attempts, 1);
}

TEST_F(QueueTest, OneStoreSharedByThreadsClaimsEachRunExactlyOnce) {
  const auto out = store().submit_study(make_study("shared", 100, 20'000), 0);
  std::mutex mutex;
  std::multiset<std::string> claimed;
  std::atomic<int> errors{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([&, t] {
      try {
        const std::string worker = "w" + std::to_string(t);
        while (const auto lease = store().claim_run(worker, 60'000, 10)) {
          store().complete_run(lease->run_id, worker, make_result(), 11);
          std::lock_guard lock(mutex);
          claimed.insert(lease->run_id);
        }
      } catch (const std::exception& e) {
        ++errors;
        std::lock_guard lock(mutex);
        ADD_FAILURE() << e.what();
      }
    });
  }
  for (auto& t : threads)
    t.join();
  EXPECT_EQ(errors.load(), 0);
  EXPECT_EQ(claimed.size(), 100u);
  EXPECT_EQ(std::set<std::string>(claimed.begin(), claimed.end()).size(), 100u);
}

// Processes, not threads: what several servers or tools on one file do.
TEST_F(QueueTest, FourProcessesClaimEachRunExactlyOnce) {
  const auto out = store().submit_study(make_study("procs", 60, 30'000), 0);
  // No open connection may cross a fork: SQLite keeps per-process lock state in memory.
  store_.reset();
  std::vector<pid_t> children;
  for (int p = 0; p < 4; ++p) {
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      int code = 0;
      try {
        Store mine(file());
        std::ofstream log(dir_ / ("claims-" + std::to_string(p)));
        const std::string worker = "p" + std::to_string(p);
        while (const auto lease = mine.claim_run(worker, 60'000, 10)) {
          mine.complete_run(lease->run_id, worker, make_result(), 11);
          log << lease->run_id << '\n';
        }
      } catch (const std::exception& e) {
        std::fprintf(stderr, "child %d: %s\n", p, e.what());
        code = 1;
      }
      std::_Exit(code);  // no gtest teardown in the child
    }
    children.push_back(pid);
  }
  for (pid_t pid : children) {
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "child " << pid;
  }
  std::multiset<std::string> claimed;
  for (int p = 0; p < 4; ++p) {
    std::ifstream in(dir_ / ("claims-" + std::to_string(p)));
    for (std::string id; std::getline(in, id);)
      claimed.insert(id);
  }
  EXPECT_EQ(claimed.size(), 60u);
  EXPECT_EQ(std::set<std::string>(claimed.begin(), claimed.end()),
            std::set<std::string>(out.run_ids.begin(), out.run_ids.end()));
  store_ = std::make_unique<Store>(file());
  EXPECT_EQ(store().get_study(out.study_id)->summary.runs, (RunCounts{0, 0, 60, 0, 0}));
}

}  // namespace
}  // namespace granular::db
