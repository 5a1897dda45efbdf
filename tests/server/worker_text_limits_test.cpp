// The text a worker sends is bounded (docs/service.md "Limits"): an id, a host, a progress
// phase or a failure's text beyond its limit is refused with INVALID_ARGUMENT naming the field
// and the limit, and nothing of it is stored.
#include <gtest/gtest.h>

#include <string>

#include "tests/support/in_process_server.hpp"

namespace granular {
namespace {

void expect_refused(const grpc::Status& s, const std::string& field, const std::string& limit) {
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << s.error_message();
  EXPECT_NE(s.error_message().find(field), std::string::npos) << s.error_message();
  EXPECT_NE(s.error_message().find("more than the limit of " + limit), std::string::npos)
      << s.error_message();
}

TEST(WorkerTextLimits, LongTextIsRefusedNamingTheFieldAndNothingIsStored) {
  testing::InProcessServer server;
  server.submit(R"({"name": "limits", "case": "A", "sizeSpans": [0.0], "particles": 60,
                    "targetStrain": 0.05, "lambdaMax": 2})");
  v1::WorkerService::Stub& stub = server.worker_stub();

  v1::RegisterWorkerRequest reg;
  reg.set_worker_id(std::string(129, 'w'));
  reg.set_slots(1);
  v1::RegisterWorkerResponse reg_resp;
  {
    grpc::ClientContext ctx;
    expect_refused(stub.RegisterWorker(&ctx, reg, &reg_resp), "worker_id", "128");
  }
  reg.set_worker_id("w1");
  reg.set_host(std::string(257, 'h'));
  {
    grpc::ClientContext ctx;
    expect_refused(stub.RegisterWorker(&ctx, reg, &reg_resp), "host", "256");
  }
  reg.set_host("node-1");
  reg.set_software_version(std::string(257, 'v'));
  {
    grpc::ClientContext ctx;
    expect_refused(stub.RegisterWorker(&ctx, reg, &reg_resp), "software_version", "256");
  }
  reg.set_software_version("1.0");
  {
    grpc::ClientContext ctx;
    ASSERT_TRUE(stub.RegisterWorker(&ctx, reg, &reg_resp).ok());
  }

  v1::ClaimRunRequest claim;
  claim.set_worker_id("w1");
  v1::ClaimRunResponse claimed;
  {
    grpc::ClientContext ctx;
    ASSERT_TRUE(stub.ClaimRun(&ctx, claim, &claimed).ok());
  }
  const std::string run = claimed.run().run_id();
  ASSERT_FALSE(run.empty());

  v1::HeartbeatRequest beat;
  beat.set_worker_id("w1");
  beat.set_run_id(run);
  beat.mutable_progress()->set_phase(std::string(300, 'p'));
  v1::HeartbeatResponse beat_resp;
  {
    grpc::ClientContext ctx;
    expect_refused(stub.Heartbeat(&ctx, beat, &beat_resp), "progress.phase", "256");
  }
  beat.mutable_progress()->set_phase("shearing");
  beat.mutable_progress()->set_name(std::string(257, 'n'));
  {
    grpc::ClientContext ctx;
    expect_refused(stub.Heartbeat(&ctx, beat, &beat_resp), "progress.name", "256");
  }
  beat.mutable_progress()->set_name("");
  beat.mutable_progress()->set_last_error(std::string(16385, 'e'));
  {
    grpc::ClientContext ctx;
    expect_refused(stub.Heartbeat(&ctx, beat, &beat_resp), "progress.last_error", "16384");
  }
  // Rows carry progress too, and the same bounds; nothing of a refused report is stored.
  v1::ReportMetricsRequest report;
  report.set_worker_id("w1");
  report.set_run_id(run);
  report.add_rows()->set_step(10);
  report.mutable_progress()->set_phase(std::string(300, 'p'));
  {
    grpc::ClientContext ctx;
    expect_refused(stub.ReportMetrics(&ctx, report, &beat_resp), "progress.phase", "256");
  }
  EXPECT_TRUE(server.store().series(run).empty());

  v1::FailRunRequest fail;
  fail.set_worker_id("w1");
  fail.set_run_id(run);
  fail.set_error(std::string(16385, 'x'));
  v1::CompleteRunResponse fail_resp;
  {
    grpc::ClientContext ctx;
    expect_refused(stub.FailRun(&ctx, fail, &fail_resp), "error", "16384");
  }
  EXPECT_EQ(server.store().get_run(run)->state, db::RunState::Running);
  fail.set_error(std::string(16384, 'x'));  // at the limit
  {
    grpc::ClientContext ctx;
    EXPECT_TRUE(stub.FailRun(&ctx, fail, &fail_resp).ok());
  }
  EXPECT_EQ(server.store().get_run(run)->state, db::RunState::Queued);
}

}  // namespace
}  // namespace granular
