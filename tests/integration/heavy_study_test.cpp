// A study of 100 000 runs, the most a study may hold, on the real server: the submit takes
// seconds; while its one transaction holds the store, reads keep answering (they have their own
// connection) and health says NOT_SERVING (--stuck-seconds); afterwards health is SERVING again
// and cancelling the whole study takes seconds. The latencies are printed, not asserted.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <thread>

#include "tests/integration/support/harness.hpp"

namespace granular::integration {
namespace {

class HeavyStudyTest : public ServiceTest {};

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

TEST_F(HeavyStudyTest, ReadsAnswerAndHealthSaysNotServingWhileAHugeSubmitHoldsTheStore) {
  ServerOptions options;
  options.extra_args = {"--stuck-seconds", "1"};
  ASSERT_NO_FATAL_FAILURE(start_server(options));
  const v1::SubmitStudyResponse small = submit(tiny_study("small", "[0.0]"), "small-1");
  ASSERT_EQ(health_status(server().channel()), 1);

  std::string seeds;
  for (int s = 1; s <= 100000; ++s) {
    if (s > 1) seeds += ',';
    seeds += std::to_string(s);
  }
  v1::SubmitStudyRequest huge;
  huge.set_study_json(R"({"name":"huge","case":"A","sizeSpans":[0.0],"lambdaMax":1,"particles":60,)"
                      R"("targetStrain":0.05,"seeds":[)" +
                      seeds + "]}");
  huge.set_request_id("huge-1");

  std::atomic<bool> submitting{true};
  grpc::Status submit_status;
  v1::SubmitStudyResponse submitted;
  double submit_seconds = 0;
  std::thread submitter([&] {
    const auto start = std::chrono::steady_clock::now();
    auto stub = server().studies();
    submit_status = stub->SubmitStudy(call_context(300s).get(), huge, &submitted);
    submit_seconds = seconds_since(start);
    submitting = false;
  });

  // Until the submit returns: list, look up and ask health, one after the other.
  auto stub = server().studies();
  bool not_serving = false;
  int reads_while_held = 0, failed_reads = 0;
  std::vector<double> latencies;
  while (submitting) {
    const int health_before = health_status(server().channel());
    const auto start = std::chrono::steady_clock::now();
    v1::ListStudiesRequest list;
    v1::ListStudiesResponse studies;
    v1::GetStudyRequest get;
    get.set_id(small.study().id());
    v1::StudyRecord record;
    const bool ok = stub->ListStudies(call_context(30s).get(), list, &studies).ok() &&
                    stub->GetStudy(call_context(30s).get(), get, &record).ok();
    latencies.push_back(seconds_since(start));
    const int health = health_status(server().channel());
    if (!ok) ++failed_reads;
    // Reads made while health said the store was held, before and after: they did not wait.
    if (ok && health_before == 2 && health == 2 && submitting) ++reads_while_held;
    not_serving = not_serving || health == 2 || health_before == 2;
    std::this_thread::sleep_for(50ms);
  }
  submitter.join();
  ASSERT_TRUE(submit_status.ok()) << submit_status.error_message();
  EXPECT_EQ(submitted.run_count(), 100000);
  EXPECT_EQ(failed_reads, 0);
  EXPECT_TRUE(not_serving) << "health said SERVING throughout a submit of " << submit_seconds
                           << " s";
  EXPECT_GE(reads_while_held, 2) << "reads waited for the submit";
  EXPECT_TRUE(eventually([&] { return health_status(server().channel()) == 1; }, 10s))
      << "health did not come back to SERVING";

  const auto cancel_start = std::chrono::steady_clock::now();
  const CliResult cancel = cli({"cancel", submitted.study().id()});
  const double cancel_seconds = seconds_since(cancel_start);
  EXPECT_EQ(cancel.exit_code, 0) << cancel.err;
  EXPECT_NE(cancel.out.find("100000 cancelled"), std::string::npos) << cancel.out;

  std::sort(latencies.begin(), latencies.end());
  std::printf(
      "submit of 100000 runs: %.2f s; cancel: %.2f s; %zu list+get pairs during the "
      "submit, latency median %.3f s, max %.3f s\n",
      submit_seconds, cancel_seconds, latencies.size(),
      latencies.empty() ? 0.0 : latencies[latencies.size() / 2],
      latencies.empty() ? 0.0 : latencies.back());
}

}  // namespace
}  // namespace granular::integration
