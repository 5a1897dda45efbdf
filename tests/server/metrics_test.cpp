// The metrics text (server/metrics.hpp): it parses as the Prometheus text format, carries the
// numbers it was given, escapes label values, and its histograms are cumulative up to +Inf.
#include <gtest/gtest.h>

#include <map>

#include "dashboard/prometheus_text.hpp"
#include "server/metrics.hpp"
#include "server/metrics_http.hpp"
#include "tests/support/in_process_server.hpp"

namespace granular::server {
namespace {

TEST(Metrics, TheTextParsesAndCarriesEveryNumber) {
  MetricsInput in;
  in.store.studies_running = 2;
  in.store.studies_succeeded = 5;
  in.store.runs = {3, 4, 50, 1, 2};
  in.store.claimable = 3;
  in.store.leases_expiring = 1;
  in.store.workers_seen = 2;
  in.store.workers_known = 7;
  in.store.artifacts = 11;
  in.store.artifact_bytes = 123456789;
  in.leases_expired_total = 6;
  in.store_file_bytes = 4096;
  in.write_held_ms = 1500;
  RpcStats stats;
  stats.record("/granular.v1.StudyService/ListStudies", 0, 0.0004);
  stats.record("/granular.v1.StudyService/ListStudies", 0, 0.03);
  stats.record("/granular.v1.StudyService/ListStudies", 3, 20.0);
  in.rpcs = stats.snapshot();
  v1::RunProgress p;
  p.set_run_id("run-1");
  p.set_name("A \"quoted\" \\ name\nnext");
  p.set_worker("w1");
  p.set_phase("shearing");
  p.set_strain(0.25);
  p.set_target_strain(4.0);
  p.set_steps_per_second(812.5);
  in.running = {p};

  const dashboard::PromText t = dashboard::parse_prometheus_text(metrics_text(in));
  EXPECT_EQ(t.types.at("granular_runs"), "gauge");
  EXPECT_EQ(t.types.at("granular_rpc_calls_total"), "counter");
  EXPECT_EQ(t.types.at("granular_rpc_duration_seconds"), "histogram");
  EXPECT_EQ(t.value("granular_studies", {{"state", "RUNNING"}}), 2);
  EXPECT_EQ(t.value("granular_studies", {{"state", "SUCCEEDED"}}), 5);
  EXPECT_EQ(t.value("granular_studies", {{"state", "FAILED"}}), 0);
  EXPECT_EQ(t.value("granular_runs", {{"state", "QUEUED"}}), 3);
  EXPECT_EQ(t.value("granular_runs", {{"state", "SUCCEEDED"}}), 50);
  EXPECT_EQ(t.value("granular_runs", {{"state", "CANCELLED"}}), 2);
  EXPECT_EQ(t.value("granular_queue_depth"), 3);
  EXPECT_EQ(t.value("granular_leases_expiring"), 1);
  EXPECT_EQ(t.value("granular_leases_expired_total"), 6);
  EXPECT_EQ(t.value("granular_workers_connected"), 2);
  EXPECT_EQ(t.value("granular_workers_registered"), 7);
  EXPECT_EQ(t.value("granular_artifacts"), 11);
  EXPECT_EQ(t.value("granular_artifact_bytes"), 123456789);
  EXPECT_EQ(t.value("granular_store_bytes"), 4096);
  EXPECT_EQ(t.value("granular_store_write_held_seconds"), 1.5);
  // The run's labels, escapes undone, on its info gauge; its numbers by run id alone.
  EXPECT_EQ(
      t.value("granular_run_info", {{"name", "A \"quoted\" \\ name\nnext"}, {"phase", "shearing"}}),
      1);
  EXPECT_EQ(t.value("granular_run_strain", {{"run", "run-1"}}), 0.25);
  EXPECT_EQ(t.value("granular_run_target_strain", {{"run", "run-1"}}), 4.0);
  EXPECT_EQ(t.value("granular_run_steps_per_second", {{"run", "run-1"}}), 812.5);

  const std::string m = "/granular.v1.StudyService/ListStudies";
  EXPECT_EQ(t.value("granular_rpc_calls_total", {{"method", m}, {"code", "OK"}}), 2);
  EXPECT_EQ(t.value("granular_rpc_calls_total", {{"method", m}, {"code", "INVALID_ARGUMENT"}}), 1);
  EXPECT_EQ(t.value("granular_rpc_duration_seconds_count", {{"method", m}}), 3);
  EXPECT_NEAR(t.value("granular_rpc_duration_seconds_sum", {{"method", m}}), 20.0304, 1e-12);
  EXPECT_EQ(t.value("granular_rpc_duration_seconds_bucket", {{"method", m}, {"le", "0.001"}}), 1);
  EXPECT_EQ(t.value("granular_rpc_duration_seconds_bucket", {{"method", m}, {"le", "0.05"}}), 2);
  EXPECT_EQ(t.value("granular_rpc_duration_seconds_bucket", {{"method", m}, {"le", "0.1"}}), 2);
  EXPECT_EQ(t.value("granular_rpc_duration_seconds_bucket", {{"method", m}, {"le", "10"}}), 2);
  EXPECT_EQ(t.value("granular_rpc_duration_seconds_bucket", {{"method", m}, {"le", "+Inf"}}), 3);
  // Cumulative: never decreasing along le, method by method.
  std::map<std::string, double> last;
  for (const dashboard::PromSample& s : t.samples)
    if (s.name == "granular_rpc_duration_seconds_bucket") {
      double& before = last[s.labels.at("method")];
      EXPECT_GE(s.value, before) << s.labels.at("le");
      before = s.value;
    }
}

// Only runs the store still has RUNNING are reported: a run whose lease expired stays on the
// progress board until it is claimed again.
TEST(Metrics, OnlyRunsStillRunningAreReported) {
  testing::InProcessServer server;
  server.submit(R"({"name": "m", "case": "A", "sizeSpans": [0.0], "seeds": [1, 2],
                    "particles": 60, "targetStrain": 0.05, "lambdaMax": 2})");
  v1::ClaimRunRequest claim;
  claim.set_worker_id("w1");
  v1::ClaimRunResponse claimed;
  grpc::ClientContext ctx;
  ASSERT_TRUE(server.worker_stub().ClaimRun(&ctx, claim, &claimed).ok());
  const std::string running = claimed.run().run_id();
  std::string queued;
  for (const db::RunRecord& r : server.store().list_runs(claimed.run().study_id(), {}).items)
    if (r.id != running) queued = r.id;
  ASSERT_FALSE(queued.empty());
  ProgressBoard board;
  for (const std::string& id : {running, queued}) {
    v1::RunProgress p;
    p.set_run_id(id);
    board.update(id, p);
  }
  RpcStats rpcs;
  const MetricsInput in = gather_metrics(server.store(), board, rpcs, std::chrono::seconds(30),
                                         std::chrono::seconds(5), server.dir());
  ASSERT_EQ(in.running.size(), 1u);
  EXPECT_EQ(in.running[0].run_id(), running);
  EXPECT_EQ(in.store.runs.running, 1);
  EXPECT_EQ(in.store.runs.queued, 1);
  EXPECT_EQ(in.store.claimable, 1);
  EXPECT_GT(in.store_file_bytes, 0);
}

TEST(Metrics, TheReaderRefusesWhatIsNotTheFormat) {
  EXPECT_THROW(dashboard::parse_prometheus_text("granular_x 1\n"), std::runtime_error);
  EXPECT_THROW(dashboard::parse_prometheus_text("# HELP a b\n# TYPE a gauge\na{l=\"x} 1\n"),
               std::runtime_error);
  EXPECT_THROW(dashboard::parse_prometheus_text("# HELP a b\n# TYPE a gauge\na one\n"),
               std::runtime_error);
  EXPECT_THROW(dashboard::parse_prometheus_text("# HELP a b\n# TYPE a gauge\na 1\na 2\n"),
               std::runtime_error);
  EXPECT_THROW(dashboard::parse_prometheus_text("# HELP h b\n# TYPE h histogram\n"
                                                "h_bucket{le=\"+Inf\"} 2\nh_count 3\n"),
               std::runtime_error);
  EXPECT_NO_THROW(dashboard::parse_prometheus_text("# HELP a b\n# TYPE a gauge\na{l=\"x\"} 1\n"));
}

}  // namespace
}  // namespace granular::server

namespace granular::server {
namespace {

// --metrics-listen is parsed whole: a port with trailing text is refused, not read as 12.
TEST(MetricsHttp, AnAddressThatIsNotHostColonPortIsRefusedNamingIt) {
  for (const char* bad : {"127.0.0.1:12abc", "127.0.0.1:", "127.0.0.1", "127.0.0.1:70000"}) {
    SCOPED_TRACE(bad);
    MetricsHttp http([] { return std::string(); });
    try {
      http.start(bad);
      ADD_FAILURE() << "accepted";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("metrics"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace granular::server
