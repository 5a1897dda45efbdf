// WorkerService.ClaimRun on the server's library, in process: a lease carries the canonical
// parameters stored at submission, whose SHA-256 is the lease's params hash and which read back
// as exactly the run the study expands into.
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "study/sha256.hpp"
#include "study/study_json.hpp"
#include "study/study_runs.hpp"
#include "tests/support/in_process_server.hpp"

namespace granular {
namespace {

constexpr const char* kStudy =
    R"({"name": "claims", "case": "B", "sizeSpans": [0.2, 0.7], "particles": 50,
        "seeds": [3, 4], "targetStrain": 0.05, "lambdaMax": 2.5,
        "solver": {"tolerance": 0.001}})";

v1::RunAssignment claim(testing::InProcessServer& server, const std::string& worker) {
  v1::ClaimRunRequest req;
  req.set_worker_id(worker);
  v1::ClaimRunResponse resp;
  grpc::ClientContext ctx;
  const grpc::Status s = server.worker_stub().ClaimRun(&ctx, req, &resp);
  EXPECT_TRUE(s.ok()) << s.error_message();
  return resp.run();
}

TEST(WorkerServiceClaim, LeaseCarriesTheStoredCanonicalParameters) {
  testing::InProcessServer server;
  const v1::SubmitStudyResponse submitted = server.submit(kStudy);
  ASSERT_EQ(submitted.runs_size(), 4);
  const std::vector<RunParams> expanded = expand_runs(parse_study_json(kStudy));
  ASSERT_EQ(expanded.size(), 4u);

  std::set<std::string> seen;
  for (int i = 0; i < 4; ++i) {
    const v1::RunAssignment a = claim(server, "w1");
    ASSERT_FALSE(a.run_id().empty());
    EXPECT_TRUE(seen.insert(a.run_id()).second) << a.run_id() << " handed out twice";
    ASSERT_FALSE(a.params_text().empty());
    EXPECT_EQ(sha256_hex(a.params_text()), a.params_hash());
    const RunParams p = canonical_run_params(a.params_text(), a.params_hash());
    EXPECT_EQ(p.size_span, a.size_span());
    EXPECT_EQ(p.seed, a.seed());
    // The stored text is exactly the canonical text of one of the study's runs.
    bool found = false;
    for (const RunParams& e : expanded)
      found = found || canonical_run_text(e) == a.params_text();
    EXPECT_TRUE(found) << a.params_text();
    EXPECT_EQ(p.particles, 50);
    EXPECT_EQ(p.lambda_max, 2.5);
    EXPECT_EQ(p.tolerance, 0.001);
    EXPECT_EQ(p.shape_case, ShapeCase::B);
    // The store holds the same text and hash for the run.
    const auto record = server.store().get_run(a.run_id());
    ASSERT_TRUE(record.has_value());
    EXPECT_EQ(record->params_text, a.params_text());
    EXPECT_EQ(record->params_hash, a.params_hash());
    EXPECT_EQ(record->state, db::RunState::Running);
    EXPECT_EQ(record->lease_owner.value_or(""), "w1");
  }
  // Nothing left: an empty reply, not an error.
  EXPECT_TRUE(claim(server, "w2").run_id().empty());
}

TEST(WorkerServiceClaim, ClaimWithoutWorkerIdIsRefusedNamingTheField) {
  testing::InProcessServer server;
  server.submit(kStudy);
  v1::ClaimRunRequest req;
  v1::ClaimRunResponse resp;
  grpc::ClientContext ctx;
  const grpc::Status s = server.worker_stub().ClaimRun(&ctx, req, &resp);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("worker_id"), std::string::npos) << s.error_message();
}

}  // namespace
}  // namespace granular
