// StudyService.SubmitStudy on the server's library, in process: a study is validated, expanded
// and hashed once, each run stored with its canonical text; a bad study is refused naming the
// field, and nothing is stored.
#include <gtest/gtest.h>

#include <string>

#include "protocol/run_params.hpp"
#include "study/study_json.hpp"
#include "study/study_runs.hpp"
#include "tests/support/in_process_server.hpp"

namespace granular {
namespace {

TEST(StudyServiceSubmit, StoresEachRunsCanonicalTextOnce) {
  testing::InProcessServer server;
  const std::string json =
      R"({"name": "s", "case": "A", "sizeSpans": [0, 0.5], "lambdaMax": 2, "particles": 80, "seeds": [1, 2]})";
  const v1::SubmitStudyResponse resp = server.submit(json);
  ASSERT_EQ(resp.runs_size(), 4);
  const auto expected = expand_runs(parse_study_json(json));
  for (int i = 0; i < resp.runs_size(); ++i) {
    const auto record = server.store().get_run(resp.runs(i).id());
    ASSERT_TRUE(record.has_value());
    // Runs come back in expansion order: size spans outer, seeds inner.
    EXPECT_EQ(record->params_text, canonical_run_text(expected[std::size_t(i)]));
    EXPECT_EQ(record->params_hash, canonical_run_hash(expected[std::size_t(i)]));
    EXPECT_EQ(resp.runs(i).params_hash(), record->params_hash);
  }
}

TEST(StudyServiceSubmit, SizeSpanAboveTheLimitIsRefusedNamingTheField) {
  testing::InProcessServer server;
  v1::SubmitStudyRequest req;
  req.set_study_json(R"({"case": "A", "sizeSpans": [0.5, 0.96]})");
  v1::SubmitStudyResponse resp;
  grpc::ClientContext ctx;
  const grpc::Status s = server.study_stub().SubmitStudy(&ctx, req, &resp);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("size_spans[1]"), std::string::npos) << s.error_message();
  EXPECT_NE(s.error_message().find("0.95"), std::string::npos) << s.error_message();
  db::ListQuery all;
  EXPECT_TRUE(server.store().list_studies(all).items.empty());
}

}  // namespace
}  // namespace granular
