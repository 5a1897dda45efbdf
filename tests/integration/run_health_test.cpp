// Run health through the real programs: a run that leaves the dense flow it stands for is a
// failure, not a result — `granular-worker run` reports it and exits 1 after the study's other
// runs; through the service it is FAILED at its first attempt, its archive kept for a look,
// and an identical run of another study is not given its outcome but runs (and fails) itself.
//
// The run: 50 grains sheared at I = 1, a collisional flow; it dilates until its solid fraction
// is 0.15 below the compressed one (strain 0.43), and run health ends it there.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "tests/integration/support/harness.hpp"

namespace granular::integration {
namespace {

using json = nlohmann::json;

constexpr const char* kCollisional =
    R"({"name": "collisional", "case": "A", "sizeSpans": [0.5], "particles": 60, "lambdaMax": 2,
        "inertialNumber": 1, "seeds": [1], "targetStrain": 0.5, "solver": {"tolerance": 0.001},
        "output": {"outputEveryStrain": 0.01, "checkpointEveryStrain": 0.1}})";

// The checks that can end a run (protocol/run_health.hpp).
const std::set<std::string> kFatalChecks = {"stress", "solid_fraction", "wall_load"};

class RunHealthTest : public ServiceTest {};

TEST_F(RunHealthTest, StandaloneRunReportsTheFailureAndExitsOne) {
  const fs::path study = write_study("collisional.json", kCollisional);
  const fs::path out = dir() / "out";
  for (int attempt = 1; attempt <= 2; ++attempt) {
    Process run("run-" + std::to_string(attempt),
                {GRANULAR_WORKER_BIN, "run", study.string(), "--out", out.string()}, dir());
    ASSERT_EQ(run.wait_exit(120s).value_or(-1), 1) << read_text(run.stderr_path());
    const json printed = json::parse(read_text(run.stdout_path()));
    ASSERT_EQ(printed["runs"].size(), 1u);
    const json& r = printed["runs"][0];
    EXPECT_EQ(r.value("state", ""), "FAILED");
    EXPECT_EQ(r["health"].value("status", ""), "failed");
    // The error is health's fatal issue (which check trips first depends on the trajectory:
    // the sample dilates and its top wall flies off).
    const json* fatal = nullptr;
    for (const json& issue : r["health"]["issues"])
      if (issue.value("fatal", false)) fatal = &issue;
    ASSERT_NE(fatal, nullptr) << r.dump();
    EXPECT_TRUE(kFatalChecks.count(fatal->value("check", ""))) << r.dump();
    EXPECT_EQ(r.value("error", ""), fatal->value("check", "") + ": " + fatal->value("message", ""));
    if (attempt == 2) {  // the same command does not run it again: it would fail the same way
      EXPECT_NE(read_text(run.stderr_path()).find("already computed"), std::string::npos);
    }
  }
  const json file = json::parse(read_text(out / "A-S0.500-seed1.json"));
  EXPECT_EQ(file.value("state", ""), "FAILED");
  EXPECT_TRUE(fs::exists(out / "A-S0.500-seed1.final"));
  EXPECT_FALSE(fs::exists(out / "A-S0.500-seed1.checkpoint"));
}

TEST_F(RunHealthTest, ThroughTheServiceTheRunFailsAtOnceAndIsNeverReused) {
  start_server();  // three attempts per run by default
  start_worker("w1", {"--slots", "1"});
  const v1::SubmitStudyResponse first = submit(kCollisional, "health-1");
  ASSERT_EQ(first.runs_size(), 1);
  wait_study_ended(first.study().id(), 180s);
  const v1::RunRecord run = get_run(first.runs(0).id());
  EXPECT_EQ(run.state(), v1::RUN_STATE_FAILED);
  EXPECT_EQ(run.attempts(), 1) << "a deterministic failure was retried";
  const std::string prefix = "run health: ";
  ASSERT_EQ(run.last_error().rfind(prefix, 0), 0u) << run.last_error();
  const std::string check = run.last_error().substr(
      prefix.size(), run.last_error().find(':', prefix.size()) - prefix.size());
  EXPECT_TRUE(kFatalChecks.count(check)) << run.last_error();
  const v1::GetResultsResponse results = this->results(first.study().id());
  EXPECT_EQ(results.results_size(), 0);
  // The archive of the failed run is kept, for a look at the state it failed in.
  const auto artifacts =
      query_db(server().db_path(), "SELECT kind FROM artifacts WHERE run_id = '" + run.id() + "'");
  bool archive = false;
  for (const auto& row : artifacts)
    archive = archive || row.at(0) == "archive";
  EXPECT_TRUE(archive);

  // The same run in another study: not given the failed run's outcome, it runs itself.
  const v1::SubmitStudyResponse second = submit(kCollisional, "health-2");
  ASSERT_EQ(second.runs_size(), 1);
  EXPECT_EQ(second.runs(0).params_hash(), first.runs(0).params_hash());
  wait_study_ended(second.study().id(), 180s);
  const v1::RunRecord again = get_run(second.runs(0).id());
  EXPECT_EQ(again.state(), v1::RUN_STATE_FAILED);
  EXPECT_TRUE(again.reused_from().empty());
  EXPECT_EQ(again.attempts(), 1);
  EXPECT_EQ(again.last_error(), run.last_error());
}

}  // namespace
}  // namespace granular::integration
