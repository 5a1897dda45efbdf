// How the client shows a failed call (client/rpc_error.hpp): the google.rpc.Status the server
// serializes into grpc::Status::error_details(), and the exit code of each status.
#include <gtest/gtest.h>

#include <string>

#include "access/status_names.hpp"
#include "client/rpc_error.hpp"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"

namespace granular::client {
namespace {

// A grpc::Status as the server builds it: code and message, and the same as a serialized
// google.rpc.Status with `details` packed as Any.
template <class... Details>
grpc::Status rich_status(grpc::StatusCode code, const std::string& message,
                         const Details&... details) {
  google::rpc::Status rich;
  rich.set_code(static_cast<int>(code));
  rich.set_message(message);
  (rich.add_details()->PackFrom(details), ...);
  return grpc::Status(code, message, rich.SerializeAsString());
}

TEST(ClientRpcError, BadRequestListsEachFieldViolation) {
  google::rpc::BadRequest bad;
  auto* v = bad.add_field_violations();
  v->set_field("study.size_spans[1]");
  v->set_description("must be in [0, 0.95], got 2");
  v = bad.add_field_violations();
  v->set_field("study.particles");
  v->set_description("must be in [50, 200000], got 3");
  const grpc::Status s =
      rich_status(grpc::StatusCode::INVALID_ARGUMENT, "the study is not valid", bad);
  EXPECT_EQ(render_status(s, "h:1"),
            "error: INVALID_ARGUMENT: the study is not valid\n"
            "  field study.size_spans[1]: must be in [0, 0.95], got 2\n"
            "  field study.particles: must be in [50, 200000], got 3\n");
  EXPECT_EQ(exit_code_for(s.error_code()), 2);
}

TEST(ClientRpcError, ResourceInfoSaysWhatWasNotFound) {
  google::rpc::ResourceInfo info;
  info.set_resource_type("study");
  info.set_resource_name("st-00000000000000ff");
  const grpc::Status s = rich_status(grpc::StatusCode::NOT_FOUND, "no such study", info);
  EXPECT_EQ(render_status(s, "h:1"),
            "error: NOT_FOUND: no such study\n"
            "  study st-00000000000000ff not found\n");
  EXPECT_EQ(exit_code_for(s.error_code()), 2);
}

TEST(ClientRpcError, PreconditionFailureAndSeveralDetailsInOrder) {
  google::rpc::PreconditionFailure pre;
  auto* v = pre.add_violations();
  v->set_type("STATE");
  v->set_subject("st-1");
  v->set_description("the study has ended");
  google::rpc::ResourceInfo info;
  info.set_resource_type("run");
  info.set_resource_name("run-2");
  info.set_description("removed");
  const grpc::Status s =
      rich_status(grpc::StatusCode::FAILED_PRECONDITION, "cannot cancel", pre, info);
  EXPECT_EQ(render_status(s, "h:1"),
            "error: FAILED_PRECONDITION: cannot cancel\n"
            "  STATE st-1: the study has ended\n"
            "  run run-2 not found: removed\n");
  EXPECT_EQ(exit_code_for(s.error_code()), 1);
}

TEST(ClientRpcError, UnavailableNamesTheAddress) {
  const grpc::Status s(grpc::StatusCode::UNAVAILABLE, "failed to connect to all addresses");
  EXPECT_EQ(render_status(s, "10.0.0.7:50051"),
            "error: UNAVAILABLE: failed to connect to all addresses\n"
            "  cannot reach the server at 10.0.0.7:50051 (set with --server or "
            "GRANULAR_SERVER)\n");
  EXPECT_EQ(exit_code_for(s.error_code()), 3);
}

TEST(ClientRpcError, DeadlineNamesTheAddressAndTheTimeoutFlag) {
  const grpc::Status s(grpc::StatusCode::DEADLINE_EXCEEDED, "Deadline Exceeded");
  const std::string text = render_status(s, "h:9");
  EXPECT_EQ(text.substr(0, text.find('\n')), "error: DEADLINE_EXCEEDED: Deadline Exceeded");
  EXPECT_NE(text.find("h:9"), std::string::npos);
  EXPECT_NE(text.find("--timeout"), std::string::npos);
  EXPECT_EQ(exit_code_for(s.error_code()), 1);
}

TEST(ClientRpcError, PlainStatusAndUndecodableDetailsGiveOneLine) {
  EXPECT_EQ(render_status(grpc::Status(grpc::StatusCode::INTERNAL, "boom"), "h:1"),
            "error: INTERNAL: boom\n");
  EXPECT_EQ(
      render_status(grpc::Status(grpc::StatusCode::INTERNAL, "boom", "\xff\xff garbage"), "h:1"),
      "error: INTERNAL: boom\n");
  // A detail of a type the client does not know is skipped.
  google::rpc::Status unknown_detail;
  unknown_detail.add_details()->set_type_url("type.googleapis.com/other.Thing");
  EXPECT_EQ(
      render_status(
          grpc::Status(grpc::StatusCode::ABORTED, "x", unknown_detail.SerializeAsString()), "h:1"),
      "error: ABORTED: x\n");
}

TEST(ClientRpcError, MessageFallsBackToTheRichStatus) {
  google::rpc::Status rich;
  rich.set_code(static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  rich.set_message("from the details");
  const grpc::Status s(grpc::StatusCode::INVALID_ARGUMENT, "", rich.SerializeAsString());
  EXPECT_EQ(render_status(s, "h:1"), "error: INVALID_ARGUMENT: from the details\n");
}

TEST(ClientRpcError, CodeNamesAndExitCodes) {
  EXPECT_EQ(access::status_code_name(grpc::StatusCode::OK), "OK");
  EXPECT_EQ(access::status_code_name(grpc::StatusCode::CANCELLED), "CANCELLED");
  EXPECT_EQ(access::status_code_name(grpc::StatusCode::RESOURCE_EXHAUSTED), "RESOURCE_EXHAUSTED");
  EXPECT_EQ(access::status_code_name(grpc::StatusCode::UNAUTHENTICATED), "UNAUTHENTICATED");
  EXPECT_EQ(access::status_code_name(static_cast<grpc::StatusCode>(20)), "UNKNOWN");
  EXPECT_EQ(exit_code_for(grpc::StatusCode::OK), 0);
  EXPECT_EQ(exit_code_for(grpc::StatusCode::PERMISSION_DENIED), 4);
  EXPECT_EQ(exit_code_for(grpc::StatusCode::UNAUTHENTICATED), 4);
  EXPECT_EQ(exit_code_for(grpc::StatusCode::INTERNAL), 1);
}

TEST(ClientRpcError, CheckThrowsOnlyOnFailure) {
  EXPECT_NO_THROW(check(grpc::Status::OK));
  try {
    check(grpc::Status(grpc::StatusCode::NOT_FOUND, "gone"));
    FAIL() << "no throw";
  } catch (const RpcError& e) {
    EXPECT_EQ(e.status().error_code(), grpc::StatusCode::NOT_FOUND);
    EXPECT_STREQ(e.what(), "gone");
  }
}

}  // namespace
}  // namespace granular::client
