// Errors of the client and how they are shown: a failed call's grpc::Status with the
// google.rpc.Status details the server attaches (BadRequest, ResourceInfo,
// PreconditionFailure), and the exit code each error gives.
//
// Exit codes: 0 success; 1 other failures (and a watched study that did not succeed);
// 2 the request was wrong (INVALID_ARGUMENT, NOT_FOUND, a bad command line, a missing file);
// 3 the server could not be reached (UNAVAILABLE).
#pragma once

#include <grpcpp/grpcpp.h>

#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

namespace granular::client {

inline constexpr int kExitFailure = 1;
inline constexpr int kExitBadRequest = 2;
inline constexpr int kExitUnavailable = 3;
inline constexpr int kExitDenied = 4;  // UNAUTHENTICATED, PERMISSION_DENIED

// An error found by the client itself (a file that cannot be read, an id of the wrong kind),
// with the exit code it gives. Shown as "error: <what>".
class ClientError : public std::runtime_error {
 public:
  ClientError(int exit_code, const std::string& what)
      : std::runtime_error(what), exit_code_(exit_code) {}
  int exit_code() const { return exit_code_; }

 private:
  int exit_code_;
};

// A call that failed: the status as the server (or gRPC) returned it.
class RpcError : public std::runtime_error {
 public:
  explicit RpcError(grpc::Status status)
      : std::runtime_error(status.error_message()), status_(std::move(status)) {}
  const grpc::Status& status() const { return status_; }

 private:
  grpc::Status status_;
};

// Throws RpcError unless the status is OK.
void check(const grpc::Status& status);

int exit_code_for(grpc::StatusCode code);

// The text shown for a failed call, one line or more, each ending in '\n':
//   error: <CODE>: <message>
//     field <field>: <description>        (each BadRequest field violation)
//     <type> <name> not found             (ResourceInfo)
//     <type> <subject>: <description>     (each PreconditionFailure violation)
// UNAVAILABLE and DEADLINE_EXCEEDED add a line naming `address`, the server dialled. Details
// that cannot be decoded are skipped: the first line alone still says what happened.
std::string render_status(const grpc::Status& status, std::string_view address);

}  // namespace granular::client
