// UploadArtifact keeps only this run's archive and checkpoint, and CompleteRun takes only a
// result that the run's finished archive backs (server/artifact_check.hpp): random bytes,
// another run's archive, a checkpoint of other parameters, a result without an archive or
// unlike its archive are refused naming what is wrong, and the stored file stays as it was.
#include <gtest/gtest.h>

#include <string>

#include "tests/support/in_process_server.hpp"
#include "tests/support/run_artifacts.hpp"

namespace granular {
namespace {

constexpr const char* kStudy =
    R"({"name": "artifacts", "case": "A", "sizeSpans": [0.0], "seeds": [1, 2], "particles": 60,
        "targetStrain": 0.05, "lambdaMax": 2})";

v1::RunResult result_for(const std::string& run) {
  v1::RunResult r;
  r.set_run_id(run);
  r.set_rows(12);
  r.set_from_strain(0.04);
  r.set_compression_reached(true);
  r.set_compression_solid_fraction(0.81);
  r.mutable_solid_fraction()->set_mean(0.80);
  r.mutable_q_over_p()->set_mean(0.41);
  r.mutable_q_over_p()->set_std(0.03);
  r.mutable_p()->set_mean(1.0);
  r.mutable_coordination()->set_mean(3.9);
  r.set_details_json("{}");
  return r;
}

class ArtifactCheck : public ::testing::Test {
 protected:
  void SetUp() override {
    server_.submit(kStudy);
    for (v1::RunAssignment* a : {&mine_, &other_}) {
      v1::ClaimRunRequest claim;
      claim.set_worker_id("w1");
      v1::ClaimRunResponse claimed;
      grpc::ClientContext ctx;
      ASSERT_TRUE(server_.worker_stub().ClaimRun(&ctx, claim, &claimed).ok());
      ASSERT_TRUE(claimed.has_run());
      *a = claimed.run();
    }
    ASSERT_NE(mine_.params_hash(), other_.params_hash());
  }

  grpc::Status upload(const std::string& kind, const std::string& bytes) {
    return testing::upload_artifact(server_.worker_stub(), "w1", mine_.run_id(), kind, bytes);
  }

  grpc::Status complete(const v1::RunResult& result) {
    v1::CompleteRunRequest req;
    req.set_worker_id("w1");
    req.set_run_id(mine_.run_id());
    *req.mutable_result() = result;
    v1::CompleteRunResponse resp;
    grpc::ClientContext ctx;
    return server_.worker_stub().CompleteRun(&ctx, req, &resp);
  }

  std::string stored(const std::string& kind) {
    const auto a = server_.store().get_artifact(mine_.run_id(), kind);
    return a ? testing::file_bytes(a->path) : std::string();
  }

  testing::InProcessServer server_;
  v1::RunAssignment mine_, other_;
};

void expect_refused(const grpc::Status& s, const std::string& part) {
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << s.error_message();
  EXPECT_NE(s.error_message().find(part), std::string::npos) << s.error_message();
}

TEST_F(ArtifactCheck, OnlyThisRunsArchiveReplacesTheStoredOne) {
  const std::string partial = testing::archive_bytes(mine_, {}, /*finished=*/false);
  ASSERT_TRUE(upload("archive", partial).ok()) << "a partial archive of the run is kept";
  EXPECT_EQ(stored("archive"), partial);

  expect_refused(upload("archive", std::string(5000, 'x')), "not a valid run archive");
  expect_refused(upload("archive", testing::checkpoint_bytes(mine_)), "not a valid run archive");
  const grpc::Status foreign = upload("archive", testing::archive_bytes(other_, {}, false));
  expect_refused(foreign, other_.params_hash());
  expect_refused(foreign, mine_.params_hash());
  EXPECT_EQ(stored("archive"), partial) << "a refused upload changed the stored archive";
  EXPECT_EQ(server_.store().list_artifacts(mine_.run_id()).size(), 1u);
}

TEST_F(ArtifactCheck, OnlyACheckpointOfThisRunsParametersIsKept) {
  const std::string mine = testing::checkpoint_bytes(mine_, "first");
  ASSERT_TRUE(upload("checkpoint", mine).ok());
  expect_refused(upload("checkpoint", "GRNSHEAR but nothing else"), "unsupported version");
  expect_refused(upload("checkpoint", std::string(100, '\0')), "not a granular shear checkpoint");
  expect_refused(upload("checkpoint", testing::checkpoint_bytes(other_)),
                 "made for other run parameters (seed 2 where the run has 1)");
  expect_refused(upload("checkpoint", testing::archive_bytes(mine_, {})),
                 "not a granular shear checkpoint");
  EXPECT_EQ(stored("checkpoint"), mine);
}

TEST_F(ArtifactCheck, AResultIsTakenOnlyWithTheFinishedArchiveThatHoldsIt) {
  const v1::RunResult result = result_for(mine_.run_id());
  expect_refused(complete(result), "has no archive");
  ASSERT_TRUE(upload("archive", testing::archive_bytes(mine_, result, /*finished=*/false)).ok());
  expect_refused(complete(result), "not complete");
  ASSERT_TRUE(upload("archive", testing::archive_bytes(mine_, result)).ok());

  v1::RunResult other = result;
  other.mutable_q_over_p()->set_mean(0.42);
  expect_refused(complete(other),
                 "q_over_p 0.41999999999999998 +- 0.029999999999999999 is not "
                 "the archive's 0.40999999999999998");
  other = result;
  other.set_rows(13);
  expect_refused(complete(other), "rows 13 is not the archive's 12");
  other = result;
  other.mutable_coordination()->set_std(0.5);
  expect_refused(complete(other), "coordination");
  EXPECT_EQ(server_.store().get_run(mine_.run_id())->state, db::RunState::Running);

  const grpc::Status s = complete(result);
  EXPECT_TRUE(s.ok()) << s.error_message();
  EXPECT_EQ(server_.store().get_run(mine_.run_id())->state, db::RunState::Succeeded);
}

}  // namespace
}  // namespace granular
