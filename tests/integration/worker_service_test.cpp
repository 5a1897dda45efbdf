// WorkerService on the real server, spoken directly through stubs: fake workers that lease runs
// and report without simulating anything.
//
// Twenty claimers race for a hundred queued runs: each run is handed out exactly once. The
// claimers are threads, each with its own gRPC channel (its own connection), completing each
// run at once with a dummy result and an archive made for it (tests/support/run_artifacts.hpp):
// a hundred real simulations would take far too long.
//
// A worker that loses its lease in the middle of an upload must not replace the artifact of
// the run's new owner.
#include <gtest/gtest.h>

#include <atomic>
#include <latch>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "study/sha256.hpp"
#include "tests/integration/support/harness.hpp"
#include "tests/support/run_artifacts.hpp"

namespace granular::integration {
namespace {

class WorkerServiceTest : public ServiceTest {};

v1::RunResult dummy_result(const std::string& run_id) {
  v1::RunResult r;
  r.set_run_id(run_id);
  r.mutable_q_over_p()->set_mean(0.3);
  r.mutable_solid_fraction()->set_mean(0.8);
  r.mutable_p()->set_mean(1.0);
  r.set_rows(1);
  r.set_compression_reached(true);  // the server checks a result (server/result_check.hpp)
  r.set_compression_solid_fraction(0.8);
  r.set_details_json("{}");
  return r;
}

TEST_F(WorkerServiceTest, TwentyClaimersTakeEachOfAHundredRunsOnce) {
  ServerOptions options;
  options.lease_seconds = 120;  // nothing may expire and be handed out again
  ASSERT_NO_FATAL_FAILURE(start_server(options));
  std::string seeds;
  for (int s = 1; s <= 100; ++s)
    seeds += (s > 1 ? ", " : "") + std::to_string(s);
  const v1::SubmitStudyResponse submitted = submit(
      R"({"name": "race", "case": "A", "sizeSpans": [0.5], "lambdaMax": 1, "particles": 50, "seeds": [)" +
          seeds + R"(], "targetStrain": 0.05, "output": {"outputEveryStrain": 0.005}})",
      "race-1");
  ASSERT_EQ(submitted.runs_size(), 100);
  std::set<std::string> queued;
  for (const v1::RunRecord& r : submitted.runs())
    queued.insert(r.id());
  ASSERT_EQ(queued.size(), 100u);

  constexpr int kClaimers = 20;
  std::mutex mutex;
  std::multiset<std::string> claimed;
  std::map<std::string, std::string> owner;  // run -> claimer
  std::vector<std::string> errors;
  std::atomic<int> completed{0};
  std::latch start(kClaimers);
  std::vector<std::thread> threads;
  for (int k = 0; k < kClaimers; ++k) {
    threads.emplace_back([&, k] {
      const std::string id = "claimer-" + std::to_string(k);
      auto stub = server().workers();  // a channel of its own
      const auto fail = [&](const std::string& what, const grpc::Status& s) {
        std::lock_guard lock(mutex);
        errors.push_back(id + " " + what + ": " + std::to_string(int(s.error_code())) + " " +
                         s.error_message());
      };
      {
        v1::RegisterWorkerRequest req;
        req.set_worker_id(id);
        req.set_host("test");
        req.set_slots(1);
        v1::RegisterWorkerResponse resp;
        auto ctx = call_context(30s);
        ctx->set_wait_for_ready(true);
        if (const auto s = stub->RegisterWorker(ctx.get(), req, &resp); !s.ok())
          fail("RegisterWorker", s);
      }
      start.arrive_and_wait();  // all at once
      for (;;) {
        v1::ClaimRunRequest req;
        req.set_worker_id(id);
        v1::ClaimRunResponse resp;
        if (const auto s = stub->ClaimRun(call_context(30s).get(), req, &resp); !s.ok()) {
          fail("ClaimRun", s);
          return;
        }
        if (!resp.has_run()) return;  // nothing is requeued here: empty stays empty
        const v1::RunAssignment& a = resp.run();
        {
          std::lock_guard lock(mutex);
          claimed.insert(a.run_id());
          owner[a.run_id()] = id;
          if (a.attempt() != 1)
            errors.push_back(id + " got " + a.run_id() + " on attempt " +
                             std::to_string(a.attempt()));
          if (a.study_id() != submitted.study().id() || a.params_hash().size() != 64 ||
              a.study().particles() != 50)
            errors.push_back(id + ": a malformed assignment " + a.ShortDebugString());
        }
        // The server takes a result only with the run's finished archive behind it.
        if (const auto s =
                testing::upload_artifact(*stub, id, a.run_id(), "archive",
                                         testing::archive_bytes(a, dummy_result(a.run_id())));
            !s.ok()) {
          fail("UploadArtifact " + a.run_id(), s);
          continue;
        }
        v1::CompleteRunRequest done;
        done.set_worker_id(id);
        done.set_run_id(a.run_id());
        *done.mutable_result() = dummy_result(a.run_id());
        v1::CompleteRunResponse ignored;
        if (const auto s = stub->CompleteRun(call_context(30s).get(), done, &ignored); !s.ok())
          fail("CompleteRun " + a.run_id(), s);
        else
          ++completed;
      }
    });
  }
  for (std::thread& t : threads)
    t.join();

  EXPECT_TRUE(errors.empty()) << ::testing::PrintToString(errors);
  EXPECT_EQ(claimed.size(), 100u) << "claims handed out";
  const std::set<std::string> distinct(claimed.begin(), claimed.end());
  EXPECT_EQ(distinct.size(), claimed.size()) << "some run was handed out twice";
  EXPECT_EQ(distinct, queued);
  EXPECT_EQ(completed.load(), 100);
  std::set<std::string> claimers;
  for (const auto& [run, who] : owner)
    claimers.insert(who);
  EXPECT_GT(claimers.size(), 1u) << "one claimer took everything: no race happened";

  const v1::StudyRecord study = get_study(submitted.study().id());
  EXPECT_EQ(study.state(), v1::RUN_STATE_SUCCEEDED);
  EXPECT_EQ(study.counts().succeeded(), 100);
  for (const v1::RunRecord& r : list_runs(submitted.study().id()))
    EXPECT_EQ(r.attempts(), 1) << r.id();
  EXPECT_EQ(query_db(server().db_path(), "SELECT count(*) FROM results")[0][0], "100");
  EXPECT_EQ(query_db(server().db_path(), "SELECT count(*) FROM workers")[0][0], "20");
}

std::unique_ptr<v1::WorkerService::Stub> registered(const Server& server, const std::string& id) {
  auto stub = server.workers();
  v1::RegisterWorkerRequest req;
  req.set_worker_id(id);
  req.set_host("test");
  req.set_slots(1);
  v1::RegisterWorkerResponse resp;
  EXPECT_TRUE(stub->RegisterWorker(call_context().get(), req, &resp).ok());
  return stub;
}

v1::ArtifactChunk data_chunk(const std::string& content) {
  v1::ArtifactChunk chunk;
  chunk.set_data(content);
  return chunk;
}

// The artifact as the server hands it out, and the digest its header announces.
std::pair<std::string, std::string> download(v1::WorkerService::Stub& stub,
                                             const std::string& worker, const std::string& run,
                                             const std::string& kind) {
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + 10s);
  v1::DownloadArtifactRequest req;
  req.set_worker_id(worker);
  req.set_run_id(run);
  req.set_kind(kind);
  auto reader = stub.DownloadArtifact(&ctx, req);
  std::string content, digest;
  for (v1::ArtifactChunk chunk; reader->Read(&chunk);) {
    if (chunk.has_header())
      digest = chunk.header().sha256();
    else
      content += chunk.data();
  }
  const grpc::Status s = reader->Finish();
  EXPECT_TRUE(s.ok()) << s.error_message();
  return {content, digest};
}

TEST_F(WorkerServiceTest, UploadFromAWorkerThatLostItsLeaseMidwayChangesNothing) {
  ServerOptions options;
  // Short, so that the test need not wait long for the expiry, but long enough that the claim
  // and the first upload (a few gRPC calls) fit in it on a loaded machine.
  options.lease_seconds = 5;
  ASSERT_NO_FATAL_FAILURE(start_server(options));
  const v1::SubmitStudyResponse submitted = submit(tiny_study("zombie", "[0.0]"), "zombie-1");
  ASSERT_EQ(submitted.runs_size(), 1);
  const std::string run = submitted.runs(0).id();

  auto old_owner = registered(server(), "old-owner");
  v1::ClaimRunRequest claim;
  claim.set_worker_id("old-owner");
  v1::ClaimRunResponse first;
  ASSERT_TRUE(old_owner->ClaimRun(call_context().get(), claim, &first).ok());
  ASSERT_EQ(first.run().run_id(), run);
  // Three checkpoints of the run that differ (the server reads a checkpoint's header only).
  const std::string a = testing::checkpoint_bytes(first.run(), std::string(3000, 'a'));
  const std::string b = testing::checkpoint_bytes(first.run(), std::string(4000, 'b'));
  const std::string c = testing::checkpoint_bytes(first.run(), std::string(5000, 'c'));
  ASSERT_TRUE(testing::upload_artifact(*old_owner, "old-owner", run, "checkpoint", a).ok());

  // The old owner starts another upload (its header passes the lease check), then goes quiet
  // until its lease has expired and the run has a new owner with a checkpoint of its own.
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + 60s);
  v1::UploadArtifactResponse late_resp;
  auto late = old_owner->UploadArtifact(&ctx, &late_resp);
  ASSERT_TRUE(late->Write(testing::artifact_header_chunk("old-owner", run, "checkpoint", c)));
  ASSERT_TRUE(eventually([&] { return get_run(run).state() == v1::RUN_STATE_QUEUED; }, 30s));
  auto new_owner = registered(server(), "new-owner");
  claim.set_worker_id("new-owner");
  v1::ClaimRunResponse second;
  ASSERT_TRUE(new_owner->ClaimRun(call_context().get(), claim, &second).ok());
  ASSERT_EQ(second.run().run_id(), run);
  EXPECT_EQ(second.run().attempt(), 2);
  EXPECT_TRUE(second.run().has_checkpoint());
  EXPECT_EQ(download(*new_owner, "new-owner", run, "checkpoint").first, a);
  ASSERT_TRUE(testing::upload_artifact(*new_owner, "new-owner", run, "checkpoint", b).ok());

  // The rest of the stale upload arrives: refused, and the new owner's checkpoint stays.
  late->Write(data_chunk(c));
  late->WritesDone();
  const grpc::Status refused = late->Finish();
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::FAILED_PRECONDITION) << refused.error_message();
  const auto [content, digest] = download(*new_owner, "new-owner", run, "checkpoint");
  EXPECT_EQ(content.size(), b.size());
  EXPECT_TRUE(content == b) << "the checkpoint is now " << content.substr(0, 10) << "...";
  EXPECT_EQ(digest, sha256_hex(content)) << "the store's digest does not match the file";
  // And nothing of the stale upload is left beside it.
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(server().data() / "artifacts" / run))
    files.push_back(e.path().filename().string());
  EXPECT_EQ(files.size(), 1u) << ::testing::PrintToString(files);
}

}  // namespace
}  // namespace granular::integration
