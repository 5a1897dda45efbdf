// A study's life beyond the happy path: the same study submitted again (by request id, and as a
// new study whose runs reuse the first one's), and a study cancelled while its runs are running.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "tests/integration/support/harness.hpp"

namespace granular::integration {
namespace {

using json = nlohmann::json;

class LifecycleTest : public ServiceTest {};

TEST_F(LifecycleTest, IdenticalStudiesRunEachDistinctRunOnce) {
  ASSERT_NO_FATAL_FAILURE(start_server());
  start_worker("w1");
  start_worker("w2");
  const std::string text = tiny_study("dedup");

  const v1::SubmitStudyResponse first = submit(text, "dedup-a");
  ASSERT_EQ(first.runs_size(), 2);
  EXPECT_FALSE(first.existed());
  // Another request id, while the first study's runs are queued or running: a new study whose
  // runs wait for the identical ones.
  const v1::SubmitStudyResponse second = submit(text, "dedup-b");
  ASSERT_EQ(second.runs_size(), 2);
  EXPECT_FALSE(second.existed());
  EXPECT_NE(second.study().id(), first.study().id());
  for (int i = 0; i < 2; ++i) {
    EXPECT_NE(second.runs(i).id(), first.runs(i).id());
    EXPECT_EQ(second.runs(i).params_hash(), first.runs(i).params_hash());
    EXPECT_EQ(second.runs(i).reused_from(), first.runs(i).id());
  }
  // The first request id again, from the stub and from the CLI: the first study, nothing new.
  const v1::SubmitStudyResponse again = submit(text, "dedup-a");
  EXPECT_TRUE(again.existed());
  EXPECT_EQ(again.study().id(), first.study().id());
  ASSERT_EQ(again.runs_size(), 2);
  EXPECT_EQ(again.runs(0).id(), first.runs(0).id());
  EXPECT_EQ(again.runs(1).id(), first.runs(1).id());
  // The first request id with another study: refused, nothing created.
  {
    v1::SubmitStudyRequest req;
    req.set_study_json(tiny_study("dedup-other", "[0.25]"));
    req.set_request_id("dedup-a");
    v1::SubmitStudyResponse resp;
    const grpc::Status s = server().studies()->SubmitStudy(call_context().get(), req, &resp);
    EXPECT_TRUE(s.error_code() == grpc::StatusCode::FAILED_PRECONDITION ||
                s.error_code() == grpc::StatusCode::ALREADY_EXISTS)
        << s.error_code() << " " << s.error_message();
    EXPECT_EQ(query_db(server().db_path(), "SELECT count(*) FROM studies")[0][0], "2");
  }
  const fs::path file = write_study("dedup", text);
  const CliResult cli_again = cli({"submit", file.string(), "--request-id", "dedup-a"});
  EXPECT_EQ(cli_again.exit_code, 0) << cli_again.err;
  EXPECT_NE(cli_again.out.find("was seen before"), std::string::npos) << cli_again.out;
  EXPECT_NE(cli_again.out.find(first.study().id()), std::string::npos) << cli_again.out;

  const v1::StudyRecord done1 = wait_study_ended(first.study().id(), 240s);
  const v1::StudyRecord done2 = wait_study_ended(second.study().id(), 30s);
  EXPECT_EQ(done1.state(), v1::RUN_STATE_SUCCEEDED);
  EXPECT_EQ(done2.state(), v1::RUN_STATE_SUCCEEDED);
  EXPECT_EQ(done2.counts().succeeded(), 2);

  // After the first study succeeded, a third submission is done at once.
  const v1::SubmitStudyResponse third = submit(text, "dedup-c");
  ASSERT_EQ(third.runs_size(), 2);
  EXPECT_EQ(third.study().state(), v1::RUN_STATE_SUCCEEDED);

  const auto first_runs = list_runs(first.study().id());
  const auto second_runs = list_runs(second.study().id());
  const auto third_runs = list_runs(third.study().id());
  ASSERT_EQ(first_runs.size(), 2u);
  ASSERT_EQ(second_runs.size(), 2u);
  ASSERT_EQ(third_runs.size(), 2u);
  const v1::GetResultsResponse r1 = results(first.study().id());
  const v1::GetResultsResponse r2 = results(second.study().id());
  ASSERT_EQ(r1.results_size(), 2);
  ASSERT_EQ(r2.results_size(), 2);
  for (std::size_t i = 0; i < 2; ++i) {
    SCOPED_TRACE(first_runs[i].name());
    EXPECT_EQ(first_runs[i].attempts(), 1);
    EXPECT_TRUE(first_runs[i].reused_from().empty());
    for (const v1::RunRecord* copy : {&second_runs[i], &third_runs[i]}) {
      EXPECT_EQ(copy->state(), v1::RUN_STATE_SUCCEEDED);
      EXPECT_EQ(copy->attempts(), 0) << "a reused run is never leased";
      EXPECT_EQ(copy->reused_from(), first_runs[i].id());
    }
    EXPECT_EQ(r2.results(int(i)).reused_from(), first_runs[i].id());
    EXPECT_EQ(r2.results(int(i)).q_over_p().mean(), r1.results(int(i)).q_over_p().mean());
    // The copy reads the computing run's series.
    EXPECT_EQ(series(second_runs[i].id()).size(), series(first_runs[i].id()).size());
  }
  const CliResult shown = cli({"show", second_runs[0].id()});
  EXPECT_EQ(shown.exit_code, 0) << shown.err;
  EXPECT_NE(shown.out.find("reused from"), std::string::npos) << shown.out;
  EXPECT_NE(shown.out.find(first_runs[0].id()), std::string::npos) << shown.out;

  // Two distinct runs, two leases in all.
  const std::string logs = worker("w1").output() + worker("w2").output();
  EXPECT_EQ(count_of(logs, "): leased, attempt"), 2) << logs;
  EXPECT_EQ(count_of(server().log(), ") leased to w"), 2);
  EXPECT_EQ(query_db(server().db_path(), "SELECT sum(attempts) FROM runs")[0][0], "2");
}

TEST_F(LifecycleTest, CancelStopsRunningRunsAndFreesTheirWorkers) {
  ServerOptions options;
  options.heartbeat_seconds = 1;
  ASSERT_NO_FATAL_FAILURE(start_server(options));
  start_worker("w1");
  start_worker("w2");
  // Far too long to end by itself within the test.
  const v1::SubmitStudyResponse submitted =
      submit(tiny_study("long", "[0.0, 0.5]", 4.0, 0.5), "long-1");
  ASSERT_EQ(submitted.runs_size(), 2);
  const std::string study_id = submitted.study().id();
  ASSERT_TRUE(eventually(
      [&] {
        const auto runs = list_runs(study_id);
        return runs.size() == 2 && runs[0].state() == v1::RUN_STATE_RUNNING &&
               runs[1].state() == v1::RUN_STATE_RUNNING &&
               (runs[0].progress_strain() > 0.0 || runs[1].progress_strain() > 0.0);
      },
      180s, 100ms))
      << get_study(study_id).ShortDebugString();

  const CliResult cancelled = cli({"cancel", study_id});
  ASSERT_EQ(cancelled.exit_code, 0) << cancelled.err;
  EXPECT_NE(cancelled.out.find("cancel requested"), std::string::npos) << cancelled.out;
  const auto t0 = std::chrono::steady_clock::now();
  const v1::StudyRecord study = wait_study_ended(study_id, 15s);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(seconds, 10.0) << "the running runs took " << seconds << " s to stop";
  EXPECT_EQ(study.state(), v1::RUN_STATE_CANCELLED);
  EXPECT_TRUE(study.cancel_requested());
  EXPECT_EQ(study.counts().cancelled(), 2);
  for (const v1::RunRecord& r : list_runs(study_id)) {
    SCOPED_TRACE(r.ShortDebugString());
    EXPECT_EQ(r.state(), v1::RUN_STATE_CANCELLED);
    EXPECT_LT(r.progress_strain(), 4.0);
    EXPECT_TRUE(r.lease_owner().empty());
    // The worker that ran it says so, once it has heard of the cancel (at its next heartbeat,
    // which may come after the store has ended the study).
    const std::string line = r.id() + " (" + r.name() + "): cancelled";
    EXPECT_TRUE(eventually(
        [&] { return count_of(worker("w1").output() + worker("w2").output(), line) >= 1; }, 15s))
        << worker("w1").output() + worker("w2").output();
    EXPECT_EQ(count_of(worker("w1").output() + worker("w2").output(), line), 1);
  }
  EXPECT_TRUE(worker("w1").running());
  EXPECT_TRUE(worker("w2").running());
  // Cancelling again is harmless and changes nothing.
  EXPECT_EQ(cli({"cancel", study_id}).exit_code, 0);

  // Both workers are free again: a new study's runs go to both.
  const v1::SubmitStudyResponse next = submit(tiny_study("after-cancel"), "after-1");
  ASSERT_EQ(next.runs_size(), 2);
  const v1::StudyRecord after = wait_study_ended(next.study().id(), 240s);
  EXPECT_EQ(after.state(), v1::RUN_STATE_SUCCEEDED);
  // "completed" is logged once CompleteRun has returned, maybe just after the study ended.
  EXPECT_TRUE(eventually(
      [&] { return count_of(worker("w1").output() + worker("w2").output(), "): completed") >= 2; },
      15s));
  const std::string w1 = worker("w1").output(), w2 = worker("w2").output();
  EXPECT_EQ(count_of(w1 + w2, "): completed"), 2);
  for (const std::string& log : {w1, w2}) {
    const bool took_one = log.find(next.runs(0).id()) != std::string::npos ||
                          log.find(next.runs(1).id()) != std::string::npos;
    EXPECT_TRUE(took_one) << log;
  }
}

}  // namespace
}  // namespace granular::integration
