// A leased run on the worker's library against the server's library in the same process: the
// worker runs the parameters the lease carries (one hash, no expansion) and the server stores
// its rows and result; a lease whose parameter text does not match its hash fails with both
// named, before any simulation.
#include "worker/leased_run.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <string>
#include <thread>

#include "archive/archive.hpp"
#include "study/study_runs.hpp"
#include "tests/support/in_process_server.hpp"

namespace granular {
namespace {

using namespace std::chrono_literals;

constexpr const char* kStudy =
    R"({"name": "leased", "case": "A", "sizeSpans": [0.4], "particles": 50, "seeds": [9],
        "targetStrain": 0.02, "inertialNumber": 0.01, "lambdaMax": 2,
        "solver": {"tolerance": 0.001},
        "output": {"outputEveryStrain": 0.005, "checkpointEveryStrain": 0.01}})";

class LeasedRunTest : public ::testing::Test {
 protected:
  LeasedRunTest() : link_(server_.address(), "w-test", stop_) {
    link_.register_worker(1, "localhost");
    options_.work_dir = server_.dir() / "worker";
    options_.heartbeat = 200ms;
    options_.metrics_every = 100ms;
  }

  // The steps of the frames of the run's archive on the server, each after the one before.
  void expect_frames_strictly_increasing(const std::string& run_id) {
    const auto stored = server_.store().get_artifact(run_id, "archive");
    ASSERT_TRUE(stored.has_value());
    const archive::Reader reader = archive::Reader::open(stored->path);
    ASSERT_GE(reader.frame_count(), 2u);
    for (std::size_t k = 1; k < reader.frame_count(); ++k)
      EXPECT_GT(reader.frame_step(k), reader.frame_step(k - 1)) << "frame " << k;
  }

  testing::InProcessServer server_;
  std::atomic<bool> stop_{false};
  ServerLink link_;
  LeasedRunOptions options_;
};

TEST_F(LeasedRunTest, RunsTheLeasedParametersAndStoresTheResult) {
  const v1::SubmitStudyResponse submitted = server_.submit(kStudy);
  ASSERT_EQ(submitted.runs_size(), 1);
  const auto lease = link_.claim();
  ASSERT_TRUE(lease.has_value());
  EXPECT_EQ(run_leased(link_, *lease, options_, stop_), RunOutcome::Completed);

  const auto record = server_.store().get_run(lease->run_id());
  ASSERT_TRUE(record.has_value());
  EXPECT_EQ(record->state, db::RunState::Succeeded);
  const auto result = server_.store().result(lease->run_id());
  ASSERT_TRUE(result.has_value());
  // Every row reached the server before the result: 0.02 of strain in rows of 0.005.
  const auto rows = server_.store().series(lease->run_id());
  ASSERT_GE(rows.size(), 4u);
  EXPECT_NEAR(rows.back().strain, 0.02, 1e-4);
  // The archive was uploaded; the worker's files are gone.
  EXPECT_TRUE(server_.store().get_artifact(lease->run_id(), "archive").has_value());
  EXPECT_FALSE(std::filesystem::exists(options_.work_dir / lease->run_id()));
  // One frame per step: the compressed sample once, though its checkpoint is at that step too.
  expect_frames_strictly_increasing(lease->run_id());
}

// Stopped once it has uploaded a checkpoint, then resumed and stopped again before its first
// step, then resumed to its end: no stop writes a second frame at a step already archived.
TEST_F(LeasedRunTest, StopsAndResumesKeepOneFramePerStep) {
  server_.submit(kStudy);
  auto lease = link_.claim();
  ASSERT_TRUE(lease.has_value());
  const std::string run_id = lease->run_id();
  std::thread stopper([&] {
    for (int k = 0; k < 6000 && !stop_; ++k) {
      if (server_.store().get_artifact(run_id, "checkpoint").has_value()) stop_ = true;
      std::this_thread::sleep_for(10ms);
    }
  });
  const RunOutcome first = run_leased(link_, *lease, options_, stop_);
  stopper.join();
  ASSERT_EQ(first, RunOutcome::Stopped);

  // Resumed with the stop still asked: it stops before its first step.
  lease = link_.claim();
  ASSERT_TRUE(lease.has_value());
  ASSERT_EQ(lease->run_id(), run_id);
  ASSERT_TRUE(lease->has_checkpoint());
  EXPECT_EQ(run_leased(link_, *lease, options_, stop_), RunOutcome::Stopped);

  stop_ = false;
  lease = link_.claim();
  ASSERT_TRUE(lease.has_value());
  ASSERT_EQ(lease->run_id(), run_id);
  EXPECT_EQ(run_leased(link_, *lease, options_, stop_), RunOutcome::Completed);
  EXPECT_EQ(server_.store().get_run(run_id)->state, db::RunState::Succeeded);
  expect_frames_strictly_increasing(run_id);
}

TEST_F(LeasedRunTest, ParameterTextNotMatchingItsHashFailsTheRun) {
  server_.submit(kStudy);
  auto lease = link_.claim();
  ASSERT_TRUE(lease.has_value());
  std::string text = lease->params_text();
  const std::size_t at = text.find("particles=50");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 12, "particles=51");
  lease->set_params_text(text);
  EXPECT_EQ(run_leased(link_, *lease, options_, stop_), RunOutcome::Failed);
  const auto record = server_.store().get_run(lease->run_id());
  ASSERT_TRUE(record.has_value());
  const std::string error = record->last_error.value_or("");
  EXPECT_NE(error.find("SHA-256"), std::string::npos) << error;
  EXPECT_NE(error.find(lease->params_hash()), std::string::npos) << error;
  EXPECT_TRUE(server_.store().series(lease->run_id()).empty());
}

}  // namespace
}  // namespace granular
