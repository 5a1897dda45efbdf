// The worker's one run driver (worker/run_driver.hpp) with a sink that records what it is told:
// the order of the calls, a stop in the compression, and a run stopped at a checkpoint and
// resumed from it continuing bit for bit as the run that was never stopped.
#include "worker/run_driver.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "study/study_runs.hpp"

namespace granular {
namespace {

RunParams tiny_run() {
  RunParams p;
  p.shape_case = ShapeCase::A;
  p.size_span = 0.5;
  p.lambda_max = 2.0;
  p.particles = 40;
  p.seed = 5;
  p.inertial_number = 1e-2;
  p.target_strain = 0.03;
  p.tolerance = 1e-3;
  p.output_every_strain = 0.005;
  p.checkpoint_every_strain = 0.01;
  return p;
}

constexpr std::int64_t kCompressSteps = 1500;

bool same_row(const SeriesRow& a, const SeriesRow& b) {
  return a.step == b.step && std::memcmp(&a.strain, &b.strain, sizeof(double)) == 0 &&
         a.q_over_p == b.q_over_p && a.solid_fraction == b.solid_fraction && a.p == b.p &&
         a.sxx == b.sxx && a.syy == b.syy && a.sxy == b.sxy && a.coordination == b.coordination &&
         a.nlgs_iterations == b.nlgs_iterations && a.kinetic_energy == b.kinetic_energy &&
         a.wall_normal == b.wall_normal;
}

// Records every call; can stop after a given number of checkpoints or at once, and can
// resume from a checkpoint it was given.
class RecordingSink : public RunSink {
 public:
  std::vector<std::string> calls;
  std::vector<SeriesRow> rows;
  std::string last_checkpoint;  // the bytes of the latest save_checkpoint
  std::string resume_from;      // non-empty: resume() loads it
  int stop_after_checkpoints = -1;
  bool stop_now = false;
  nlohmann::json summary;
  ShearPhase stopped_phase = ShearPhase::Done;
  std::string failed_check;

  std::unique_ptr<SimpleShear> resume(const RunParams& params) override {
    calls.push_back("resume");
    if (resume_from.empty()) return nullptr;
    std::istringstream in(resume_from);
    return std::make_unique<SimpleShear>(SimpleShear::load_checkpoint(in, params));
  }
  void on_compressing(const SimpleShear&) override { calls.push_back("compressing"); }
  void on_compressed(SimpleShear& run, const CompressionReport& report) override {
    calls.push_back("compressed");
    EXPECT_GT(report.steps, 0);
    save(run);
  }
  void on_shear_start(const SimpleShear&) override { calls.push_back("shear_start"); }
  void on_row(const SimpleShear&, const SeriesRow& row) override { rows.push_back(row); }
  void on_checkpoint(SimpleShear& run) override {
    calls.push_back("checkpoint");
    save(run);
    ++checkpoints_;
  }
  bool should_stop() const override {
    return stop_now || (stop_after_checkpoints >= 0 && checkpoints_ >= stop_after_checkpoints);
  }
  void on_stopped(SimpleShear& run) override {
    calls.push_back("stopped");
    stopped_phase = run.phase();
  }
  void on_failed(SimpleShear&, const HealthIssue& failure, const nlohmann::json& s) override {
    calls.push_back("failed");
    failed_check = failure.check;
    summary = s;
  }
  void on_finished(SimpleShear&, const nlohmann::json& s) override {
    calls.push_back("finished");
    summary = s;
  }

 private:
  void save(const SimpleShear& run) {
    std::ostringstream out;
    run.save_checkpoint(out);
    last_checkpoint = out.str();
  }
  int checkpoints_ = 0;
};

DriveOptions options() {
  DriveOptions o;
  o.compress_steps = kCompressSteps;
  o.label = "test run";
  return o;
}

TEST(RunDriver, FreshRunCallsTheSinkInOrderAndFinishes) {
  const RunParams p = tiny_run();
  RecordingSink sink;
  const std::string hash = canonical_run_hash(p);
  ASSERT_EQ(drive_run(p, hash, options(), sink), DriveResult::Finished);
  ASSERT_GE(sink.calls.size(), 5u);
  EXPECT_EQ(sink.calls[0], "resume");
  EXPECT_EQ(sink.calls[1], "compressing");
  EXPECT_EQ(sink.calls[2], "compressed");
  EXPECT_EQ(sink.calls[3], "shear_start");
  EXPECT_EQ(sink.calls.back(), "finished");
  // Checkpoints at 0.01 and 0.02 of a 0.03 shear (none at the end: the run finishes there).
  EXPECT_EQ(std::count(sink.calls.begin(), sink.calls.end(), "checkpoint"), 2);
  // A row every 0.005 of strain, the last at the target.
  ASSERT_GE(sink.rows.size(), 6u);
  EXPECT_NEAR(sink.rows.back().strain, p.target_strain, 1e-4);
  for (std::size_t i = 1; i < sink.rows.size(); ++i)
    EXPECT_GT(sink.rows[i].step, sink.rows[i - 1].step);
  EXPECT_EQ(sink.summary.value("params_hash", ""), hash);
  EXPECT_GT(sink.summary["steady_state"].value("rows", 0), 0);
}

TEST(RunDriver, StopDuringCompressionReportsAnUncompressedRun) {
  RecordingSink sink;
  sink.stop_now = true;
  const RunParams p = tiny_run();
  EXPECT_EQ(drive_run(p, canonical_run_hash(p), options(), sink), DriveResult::Stopped);
  EXPECT_EQ(sink.calls.back(), "stopped");
  EXPECT_EQ(sink.stopped_phase, ShearPhase::Built);
  EXPECT_TRUE(sink.rows.empty());
}

TEST(RunDriver, RunEndedByRunHealthIsReportedFailedNotFinished) {
  // At I = 1 the shear is a collisional flow, not the dense one a run stands for: the sample,
  // hit at 900 P by the top wall at the start, dilates until its solid fraction is 0.15 below
  // the compressed one (run health's "solid_fraction", at strain 0.44 of 0.5). Which fatal
  // check comes first follows the trajectory: with the solve's arithmetic rounded otherwise,
  // the same run was ended at strain 0.01 by "stress" (1.06e3 P, above 1 000 P). Either is a
  // run ended by run health.
  RunParams p = tiny_run();
  p.inertial_number = 1.0;
  p.target_strain = 0.5;
  p.output_every_strain = 0.01;
  RecordingSink sink;
  EXPECT_EQ(drive_run(p, canonical_run_hash(p), options(), sink), DriveResult::Failed);
  EXPECT_EQ(sink.calls.back(), "failed");
  EXPECT_EQ(std::count(sink.calls.begin(), sink.calls.end(), "finished"), 0);
  EXPECT_TRUE(sink.failed_check == "solid_fraction" || sink.failed_check == "stress")
      << sink.failed_check;
  bool reported = false;
  for (const auto& issue : sink.summary["health"]["issues"])
    reported =
        reported || (issue.value("fatal", false) && issue.value("check", "") == sink.failed_check);
  EXPECT_TRUE(reported) << sink.summary["health"].dump();
  EXPECT_EQ(sink.summary["health"].value("status", ""), "failed");
  ASSERT_FALSE(sink.rows.empty());
}

TEST(RunDriver, RunResumedFromItsCheckpointContinuesBitForBit) {
  const RunParams p = tiny_run();
  const std::string hash = canonical_run_hash(p);
  RecordingSink whole;
  ASSERT_EQ(drive_run(p, hash, options(), whole), DriveResult::Finished);

  RecordingSink first;
  first.stop_after_checkpoints = 1;
  ASSERT_EQ(drive_run(p, hash, options(), first), DriveResult::Stopped);
  EXPECT_EQ(first.stopped_phase, ShearPhase::Shearing);
  ASSERT_FALSE(first.last_checkpoint.empty());

  RecordingSink second;
  second.resume_from = first.last_checkpoint;
  ASSERT_EQ(drive_run(p, hash, options(), second), DriveResult::Finished);
  EXPECT_EQ(std::count(second.calls.begin(), second.calls.end(), "compressing"), 0);
  ASSERT_FALSE(second.rows.empty());

  // The rows before the stop and after the resume are the uninterrupted run's rows.
  std::vector<SeriesRow> joined;
  for (const SeriesRow& r : first.rows)
    if (r.step <= second.rows.front().step - 1) joined.push_back(r);
  joined.insert(joined.end(), second.rows.begin(), second.rows.end());
  ASSERT_EQ(joined.size(), whole.rows.size());
  for (std::size_t i = 0; i < joined.size(); ++i)
    EXPECT_TRUE(same_row(joined[i], whole.rows[i])) << "row " << i << " step " << joined[i].step;
  EXPECT_EQ(second.summary.dump(), whole.summary.dump());
}

}  // namespace
}  // namespace granular
