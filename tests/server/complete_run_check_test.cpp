// WorkerService.CompleteRun refuses a result no granular flow can have, naming the field, and
// stores nothing: the run stays RUNNING for its worker to fail, and no other study can reuse it.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "server/result_check.hpp"
#include "study/study_error.hpp"
#include "tests/support/in_process_server.hpp"
#include "tests/support/run_artifacts.hpp"

namespace granular {
namespace {

constexpr const char* kStudy =
    R"({"name": "results", "case": "A", "sizeSpans": [0.0], "particles": 60,
        "targetStrain": 0.05, "lambdaMax": 2})";

void set(v1::MeanStd* v, double mean, double std) {
  v->set_mean(mean);
  v->set_std(std);
}

v1::RunResult sound_result() {
  v1::RunResult r;
  r.set_rows(40);
  r.set_from_strain(0.3);
  r.set_compression_reached(true);
  r.set_compression_solid_fraction(0.81);
  set(r.mutable_solid_fraction(), 0.80, 0.004);
  set(r.mutable_q_over_p(), 0.41, 0.03);
  set(r.mutable_p(), 1.0, 0.05);
  set(r.mutable_coordination(), 3.9, 0.1);
  set(r.mutable_floating_fraction(), 0.12, 0.02);
  set(r.mutable_balance_yy(), -0.001, 0.01);
  set(r.mutable_balance_xy(), std::nan(""), std::nan(""));  // an older worker's rows
  set(r.mutable_unbalanced_mean(), 0.01, 0.002);
  set(r.mutable_unbalanced_max(), 0.2, 0.05);
  r.set_capped_fraction(0.0);
  r.set_details_json(R"({"steps": 1000})");
  return r;
}

TEST(CompleteRunCheck, ASoundResultPassesAndEachBadValueIsRefusedNamingItsField) {
  EXPECT_NO_THROW(server::check_result(sound_result()));
  v1::RunResult short_compression = sound_result();
  short_compression.set_compression_reached(false);
  short_compression.add_warnings("compression: compression did not meet its criteria (0 rows)");
  EXPECT_NO_THROW(server::check_result(short_compression));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<std::pair<std::function<void(v1::RunResult&)>, std::string>> bad = {
      {[](v1::RunResult& r) { r.set_rows(0); }, "rows"},
      {[](v1::RunResult& r) { r.set_compression_reached(false); }, "compression_reached"},
      {[&](v1::RunResult& r) { r.set_from_strain(nan); }, "from_strain"},
      {[](v1::RunResult& r) { set(r.mutable_q_over_p(), 99, 0); }, "q_over_p.mean"},
      {[](v1::RunResult& r) { set(r.mutable_q_over_p(), -0.1, 0); }, "q_over_p.mean"},
      {[&](v1::RunResult& r) { set(r.mutable_q_over_p(), nan, 0); }, "q_over_p.mean"},
      {[&](v1::RunResult& r) { set(r.mutable_q_over_p(), 0.4, inf); }, "q_over_p.std"},
      {[](v1::RunResult& r) { set(r.mutable_q_over_p(), 0.4, -1); }, "q_over_p.std"},
      {[](v1::RunResult& r) { set(r.mutable_solid_fraction(), -1, 0); }, "solid_fraction.mean"},
      {[](v1::RunResult& r) { set(r.mutable_solid_fraction(), 1, 0); }, "solid_fraction.mean"},
      {[](v1::RunResult& r) { set(r.mutable_p(), 0, 0); }, "p.mean"},
      {[](v1::RunResult& r) { set(r.mutable_p(), 1e300 * 10, 0); }, "p.mean"},
      {[](v1::RunResult& r) { set(r.mutable_coordination(), 60, 0); }, "coordination.mean"},
      {[](v1::RunResult& r) { set(r.mutable_floating_fraction(), 1.5, 0); },
       "floating_fraction.mean"},
      {[](v1::RunResult& r) { r.set_compression_solid_fraction(0); }, "compression_solid_fraction"},
      {[&](v1::RunResult& r) { set(r.mutable_balance_yy(), inf, 0); }, "balance_yy.mean"},
      {[&](v1::RunResult& r) { set(r.mutable_unbalanced_max(), 0.1, -inf); }, "unbalanced_max.std"},
      {[](v1::RunResult& r) { r.set_capped_fraction(2); }, "capped_fraction"},
  };
  for (const auto& [spoil, field] : bad) {
    SCOPED_TRACE(field);
    v1::RunResult r = sound_result();
    spoil(r);
    try {
      server::check_result(r);
      ADD_FAILURE() << "accepted";
    } catch (const StudyError& e) {
      EXPECT_EQ(e.field, field) << e.what();
      EXPECT_NE(std::string(e.what()).find("(got "), std::string::npos) << e.what();
    }
  }
}

TEST(CompleteRunCheck, TheServiceStoresNothingFromARefusedResult) {
  testing::InProcessServer server;
  server.submit(kStudy);
  v1::ClaimRunRequest claim;
  claim.set_worker_id("w1");
  v1::ClaimRunResponse claimed;
  {
    grpc::ClientContext ctx;
    ASSERT_TRUE(server.worker_stub().ClaimRun(&ctx, claim, &claimed).ok());
  }
  const std::string run = claimed.run().run_id();
  ASSERT_FALSE(run.empty());
  ASSERT_TRUE(testing::upload_artifact(server.worker_stub(), "w1", run, "archive",
                                       testing::archive_bytes(claimed.run(), sound_result()))
                  .ok());

  v1::CompleteRunRequest req;
  req.set_worker_id("w1");
  req.set_run_id(run);
  *req.mutable_result() = sound_result();
  req.mutable_result()->mutable_q_over_p()->set_mean(99);
  v1::CompleteRunResponse resp;
  {
    grpc::ClientContext ctx;
    const grpc::Status s = server.worker_stub().CompleteRun(&ctx, req, &resp);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << s.error_message();
    EXPECT_NE(s.error_message().find("q_over_p.mean"), std::string::npos) << s.error_message();
  }
  EXPECT_EQ(server.store().get_run(run)->state, db::RunState::Running);

  *req.mutable_result() = sound_result();
  grpc::ClientContext ctx;
  const grpc::Status s = server.worker_stub().CompleteRun(&ctx, req, &resp);
  EXPECT_TRUE(s.ok()) << s.error_message();
  EXPECT_EQ(server.store().get_run(run)->state, db::RunState::Succeeded);
}

}  // namespace
}  // namespace granular
