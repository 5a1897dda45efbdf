// granular-server --metrics-listen: GET /metrics while a tiny study runs on a real worker and
// after it: the text parses, its counts match the store and the calls made, and it answers
// while the study runs. An address beyond loopback is refused without --insecure.
#include <gtest/gtest.h>
#include <httplib.h>

#include <thread>

#include "dashboard/prometheus_text.hpp"
#include "tests/integration/support/harness.hpp"

namespace granular::integration {
namespace {

class MetricsTest : public ServiceTest {};

dashboard::PromText scrape(int port) {
  httplib::Client http("127.0.0.1", port);
  http.set_read_timeout(10, 0);
  const auto res = http.Get("/metrics");
  if (!res) throw std::runtime_error("GET /metrics failed: " + httplib::to_string(res.error()));
  if (res->status != 200)
    throw std::runtime_error("GET /metrics: HTTP " + std::to_string(res->status));
  EXPECT_EQ(res->get_header_value("Content-Type"), "text/plain; version=0.0.4; charset=utf-8");
  return dashboard::parse_prometheus_text(res->body);
}

// A call is counted when gRPC has finished with it (server/rpc_stats.cpp), which may be just
// after its reply reached the client: the count is awaited, and then must be exactly `want`.
void expect_calls_counted(int port, const std::string& method, double want) {
  double seen = 0.0;
  const bool reached = eventually(
      [&] {
        const dashboard::PromText t = scrape(port);
        for (const dashboard::PromSample& s : t.samples)
          if (s.name == "granular_rpc_calls_total" && s.labels.count("method") &&
              s.labels.at("method") == method && s.labels.count("code") &&
              s.labels.at("code") == "OK")
            seen = s.value;
        return seen >= want;
      },
      10s, 50ms);
  EXPECT_TRUE(reached) << method << ": " << seen << " calls counted, " << want << " made";
  EXPECT_EQ(seen, want) << method;
}

TEST_F(MetricsTest, TheCountsMatchTheStoreAndTheCallsMade) {
  const fs::path port_file = dir() / "metrics-port";
  ServerOptions options;
  options.extra_args = {"--metrics-listen", "127.0.0.1:0", "--metrics-port-file",
                        port_file.string()};
  ASSERT_NO_FATAL_FAILURE(start_server(options));
  ASSERT_TRUE(eventually([&] { return !read_text(port_file).empty(); }, 10s));
  const int port = std::stoi(read_text(port_file));

  dashboard::PromText idle = scrape(port);
  EXPECT_EQ(idle.value("granular_runs", {{"state", "QUEUED"}}), 0);
  EXPECT_EQ(idle.value("granular_workers_registered"), 0);

  const v1::SubmitStudyResponse submitted = submit(tiny_study("metrics"), "metrics-1");
  const std::string study_id = submitted.study().id();
  dashboard::PromText queued = scrape(port);
  EXPECT_EQ(queued.value("granular_runs", {{"state", "QUEUED"}}), 2);
  EXPECT_EQ(queued.value("granular_queue_depth"), 2);
  EXPECT_EQ(queued.value("granular_studies", {{"state", "QUEUED"}}), 1);
  expect_calls_counted(port, "/granular.v1.StudyService/SubmitStudy", 1);

  start_worker("w1");
  // While it runs: a run in flight shows on the info gauge with its worker.
  bool saw_running = false;
  ASSERT_TRUE(eventually(
      [&] {
        const dashboard::PromText t = scrape(port);
        if (t.value("granular_runs", {{"state", "RUNNING"}}) >= 1) {
          for (const dashboard::PromSample& s : t.samples)
            if (s.name == "granular_run_info" && s.labels.at("worker") == "w1") saw_running = true;
        }
        return saw_running;
      },
      120s, 200ms));
  const v1::StudyRecord study = wait_study_ended(study_id, 240s);
  ASSERT_EQ(study.state(), v1::RUN_STATE_SUCCEEDED);

  const dashboard::PromText done = scrape(port);
  EXPECT_EQ(done.value("granular_runs", {{"state", "SUCCEEDED"}}), study.counts().succeeded());
  EXPECT_EQ(done.value("granular_runs", {{"state", "RUNNING"}}), 0);
  EXPECT_EQ(done.value("granular_studies", {{"state", "SUCCEEDED"}}), 1);
  EXPECT_EQ(done.value("granular_queue_depth"), 0);
  EXPECT_EQ(done.value("granular_workers_registered"), 1);
  EXPECT_EQ(done.value("granular_workers_connected"), 1);
  expect_calls_counted(port, "/granular.v1.WorkerService/CompleteRun", 2);
  const double claims = done.value("granular_rpc_duration_seconds_count",
                                   {{"method", "/granular.v1.WorkerService/ClaimRun"}});
  EXPECT_GE(claims, 2);
  EXPECT_EQ(done.value("granular_rpc_duration_seconds_bucket",
                       {{"method", "/granular.v1.WorkerService/ClaimRun"}, {"le", "+Inf"}}),
            claims);
  // The store's own numbers.
  const fs::path db = server().db_path();
  EXPECT_EQ(done.value("granular_artifacts"),
            std::stod(query_db(db, "SELECT count(*) FROM artifacts")[0][0]));
  EXPECT_EQ(done.value("granular_artifact_bytes"),
            std::stod(query_db(db, "SELECT sum(size) FROM artifacts")[0][0]));
  EXPECT_GT(done.value("granular_store_bytes"), 0);
  EXPECT_EQ(done.value("granular_leases_expired_total"), 0);
}

TEST_F(MetricsTest, BeyondLoopbackTheEndpointIsRefusedWithoutInsecure) {
  Process server("server-open-metrics",
                 {GRANULAR_SERVER_BIN, "--data", (dir() / "data").string(), "--listen",
                  "127.0.0.1:0", "--metrics-listen", "0.0.0.0:0"},
                 dir());
  EXPECT_EQ(server.wait_exit(30s), std::optional<int>(2)) << server.output();
  EXPECT_NE(server.output().find("refusing to serve metrics on 0.0.0.0:0"), std::string::npos)
      << server.output();
}

}  // namespace
}  // namespace granular::integration
