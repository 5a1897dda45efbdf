// What the server refuses, and how: INVALID_ARGUMENT with a google.rpc.BadRequest naming the
// field, NOT_FOUND for unknown ids; the CLI's exit code and message for them; gRPC health.
#include <gtest/gtest.h>

#include "tests/integration/support/harness.hpp"

namespace granular::integration {
namespace {

class BadInputTest : public ServiceTest {};

struct BadStudy {
  const char* label;
  std::string json;
  const char* field;  // the BadRequest field the server must name
};

std::string with(const std::string& fields) {
  return R"({"name": "bad", "case": "A", "sizeSpans": [0.5], )" + fields + "}";
}

TEST_F(BadInputTest, SubmitRefusesEachBadStudyNamingTheField) {
  ASSERT_NO_FATAL_FAILURE(start_server());
  const std::vector<BadStudy> cases = {
      {"S out of range", R"({"case": "A", "sizeSpans": [0.99]})", "study.size_spans[0]"},
      {"second S out of range", R"({"case": "A", "sizeSpans": [0.5, -0.1]})",
       "study.size_spans[1]"},
      {"lambda_min above lambda_max", with(R"("lambdaMin": 3, "lambdaMax": 2)"),
       "study.lambda_max"},
      {"too few particles", R"({"case": "A", "sizeSpans": [0.5], "particles": 10})",
       "study.particles"},
      {"too many particles", R"({"case": "A", "sizeSpans": [0.5], "particles": 10000000})",
       "study.particles"},
      {"NaN", with(R"("inertialNumber": "NaN")"), "study.inertial_number"},
      {"infinite pressure", with(R"("pressure": "Infinity")"), "study.pressure"},
      {"unknown case", R"({"case": "C", "sizeSpans": [0.5]})", "study.case"},
      {"no case", R"({"sizeSpans": [0.5]})", "study.case"},
      {"unknown field", with(R"("solver": {"bogus": 1})"), "study.solver.bogus"},
      {"malformed JSON", R"({"case": "A", "sizeSpans": [0.5)", "study_json"},
      {"not an object", "[1, 2]", "study_json"},
      {"oversized", with(R"("description": ")" + std::string((1 << 20) + 16, 'x') + "\""),
       "study_json"},
  };
  auto stub = server().studies();
  for (const BadStudy& c : cases) {
    SCOPED_TRACE(c.label);
    v1::SubmitStudyRequest req;
    req.set_study_json(c.json);
    req.set_request_id(std::string("bad-") + c.label);
    v1::SubmitStudyResponse resp;
    const grpc::Status s = stub->SubmitStudy(call_context().get(), req, &resp);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << s.error_message();
    EXPECT_EQ(bad_request_fields(s), std::vector<std::string>{c.field}) << s.error_message();
    EXPECT_NE(s.error_message().find(c.field), std::string::npos) << s.error_message();
  }

  // The same checks for a study sent as a message.
  {
    v1::SubmitStudyRequest req;
    req.mutable_study()->set_case_(v1::Study::A);
    req.mutable_study()->add_size_spans(0.5);
    req.mutable_study()->add_size_spans(0.99);
    v1::SubmitStudyResponse resp;
    const grpc::Status s = stub->SubmitStudy(call_context().get(), req, &resp);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_EQ(bad_request_fields(s), std::vector<std::string>{"study.size_spans[1]"});
  }
  {
    v1::SubmitStudyRequest req;
    req.set_study_json(tiny_study("ok"));
    req.set_request_id(std::string(129, 'r'));
    v1::SubmitStudyResponse resp;
    const grpc::Status s = stub->SubmitStudy(call_context().get(), req, &resp);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_EQ(bad_request_fields(s), std::vector<std::string>{"request_id"});
  }
  {
    v1::SubmitStudyRequest req;  // neither a message nor JSON
    v1::SubmitStudyResponse resp;
    const grpc::Status s = stub->SubmitStudy(call_context().get(), req, &resp);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_EQ(bad_request_fields(s), std::vector<std::string>{"study"});
  }

  // Nothing was created by any of them.
  v1::ListStudiesRequest list;
  v1::ListStudiesResponse studies;
  ASSERT_TRUE(stub->ListStudies(call_context().get(), list, &studies).ok());
  EXPECT_EQ(studies.studies_size(), 0);
  EXPECT_EQ(query_db(server().db_path(), "SELECT count(*) FROM runs")[0][0], "0");
}

TEST_F(BadInputTest, CliExitsWithTwoAndNamesTheField) {
  ASSERT_NO_FATAL_FAILURE(start_server());
  const fs::path range = write_study("range", R"({"case": "A", "sizeSpans": [0.99]})");
  const CliResult r1 = cli({"submit", range.string()});
  EXPECT_EQ(r1.exit_code, 2) << r1.err;
  EXPECT_NE(r1.err.find("INVALID_ARGUMENT"), std::string::npos) << r1.err;
  EXPECT_NE(r1.err.find("field study.size_spans[0]"), std::string::npos) << r1.err;
  EXPECT_EQ(r1.out, "");

  const fs::path particles = write_study("particles", with(R"("particles": 10)"));
  const CliResult r2 = cli({"submit", particles.string()});
  EXPECT_EQ(r2.exit_code, 2) << r2.err;
  EXPECT_NE(r2.err.find("field study.particles"), std::string::npos) << r2.err;

  const fs::path broken = write_study("broken", R"({"case": "A", "sizeSpans": )");
  const CliResult r3 = cli({"submit", broken.string()});
  EXPECT_EQ(r3.exit_code, 2) << r3.err;
  EXPECT_NE(r3.err.find("field study_json"), std::string::npos) << r3.err;

  const CliResult r4 = cli({"show", "st-00000000deadbeef"});
  EXPECT_EQ(r4.exit_code, 2) << r4.err;
  EXPECT_NE(r4.err.find("NOT_FOUND"), std::string::npos) << r4.err;
}

TEST_F(BadInputTest, UnknownIdsAreNotFound) {
  ASSERT_NO_FATAL_FAILURE(start_server());
  auto stub = server().studies();
  const std::string study = "st-00000000deadbeef", run = "run-00000000deadbeef";
  const auto expect_not_found = [](const char* call, const grpc::Status& s) {
    EXPECT_EQ(s.error_code(), grpc::StatusCode::NOT_FOUND) << call << ": " << s.error_message();
  };
  {
    v1::GetStudyRequest req;
    req.set_id(study);
    v1::StudyRecord resp;
    expect_not_found("GetStudy", stub->GetStudy(call_context().get(), req, &resp));
  }
  {
    v1::GetRunRequest req;
    req.set_id(run);
    v1::RunRecord resp;
    expect_not_found("GetRun", stub->GetRun(call_context().get(), req, &resp));
  }
  {
    v1::CancelStudyRequest req;
    req.set_id(study);
    v1::StudyRecord resp;
    expect_not_found("CancelStudy", stub->CancelStudy(call_context().get(), req, &resp));
  }
  {
    v1::QueryFrameRequest req;
    req.set_run_id(run);
    v1::QueryFrameResponse resp;
    expect_not_found("QueryFrame", stub->QueryFrame(call_context().get(), req, &resp));
  }
  {
    v1::GetPictureRequest req;
    req.set_run_id(run);
    v1::GetPictureResponse resp;
    expect_not_found("GetPicture", stub->GetPicture(call_context().get(), req, &resp));
  }
  {
    v1::ListRunsRequest req;
    req.set_study_id(study);
    v1::ListRunsResponse resp;
    expect_not_found("ListRuns", stub->ListRuns(call_context().get(), req, &resp));
  }
  {
    v1::GetResultsRequest req;
    req.set_study_id(study);
    v1::GetResultsResponse resp;
    expect_not_found("GetResults", stub->GetResults(call_context().get(), req, &resp));
  }
  {
    v1::GetSeriesRequest req;
    req.set_run_id(run);
    v1::GetSeriesResponse resp;
    expect_not_found("GetSeries", stub->GetSeries(call_context().get(), req, &resp));
  }
  {
    v1::WatchStudyRequest req;
    req.set_id(study);
    auto ctx = call_context();
    auto reader = stub->WatchStudy(ctx.get(), req);
    v1::StudyEvent event;
    EXPECT_FALSE(reader->Read(&event));
    expect_not_found("WatchStudy", reader->Finish());
  }
  // A known run without an archive yet is NOT_FOUND too, not an internal error.
  const v1::SubmitStudyResponse queued = submit(tiny_study("queued"), "queued-1");
  ASSERT_EQ(queued.runs_size(), 2);
  {
    v1::QueryFrameRequest req;
    req.set_run_id(queued.runs(0).id());
    v1::QueryFrameResponse resp;
    expect_not_found("QueryFrame of a queued run",
                     stub->QueryFrame(call_context().get(), req, &resp));
  }
}

// List queries: a bad filter, page token or page size is refused naming that field.
TEST_F(BadInputTest, ListQueriesNameTheBadField) {
  ASSERT_NO_FATAL_FAILURE(start_server());
  auto stub = server().studies();
  struct Case {
    const char* label;
    std::string filter, token;
    int page_size;
    const char* field;
  };
  const std::vector<Case> cases = {
      {"unknown filter key", "colour=red", "", 0, "filter"},
      {"unknown state", "state=SLEEPING", "", 0, "filter"},
      {"not a token", "", "not-a-token", 0, "page_token"},
      {"negative page size", "", "", -1, "page_size"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.label);
    v1::ListStudiesRequest req;
    req.set_filter(c.filter);
    req.set_page_token(c.token);
    req.set_page_size(c.page_size);
    v1::ListStudiesResponse resp;
    const grpc::Status s = stub->ListStudies(call_context().get(), req, &resp);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << s.error_message();
    EXPECT_EQ(bad_request_fields(s), std::vector<std::string>{c.field}) << s.error_message();
  }
}

TEST_F(BadInputTest, HealthCheckSaysServing) {
  ASSERT_NO_FATAL_FAILURE(start_server());
  EXPECT_EQ(health_status(server().channel()), 1);
}

}  // namespace
}  // namespace granular::integration
