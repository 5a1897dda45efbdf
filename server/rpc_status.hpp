// gRPC statuses with google.rpc error details, and the one mapping from the domain's
// exceptions to them: every service method ends in `catch (...) { return status_of_current(); }`.
//
//   StudyError, std::invalid_argument   INVALID_ARGUMENT + BadRequest (the field)
//   db::NotFound                        NOT_FOUND + ResourceInfo
//   db::LeaseLost                       FAILED_PRECONDITION + PreconditionFailure "LEASE"
//   db::Conflict                        FAILED_PRECONDITION + PreconditionFailure "STATE"
//   db::Busy, server::Unavailable       UNAVAILABLE (the client retries)
//   anything else                       INTERNAL, logged
#pragma once

#include <grpcpp/grpcpp.h>

#include <stdexcept>
#include <string>

namespace granular::server {

// Work the server could not do now (a check that ran out of time under load, no process to run
// it in): nothing is wrong with the request, and the same call may succeed later.
class Unavailable : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

grpc::Status invalid_argument(const std::string& field, const std::string& description);
grpc::Status not_found(const std::string& type, const std::string& name);
grpc::Status failed_precondition(const std::string& type, const std::string& subject,
                                 const std::string& description);

// The status of the exception being handled; `field_prefix` is put before a StudyError's field
// ("study." for SubmitStudyRequest.study, "study_json" when the study came as text).
grpc::Status status_of_current(const std::string& field_prefix = "");

}  // namespace granular::server
