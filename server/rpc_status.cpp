#include "server/rpc_status.hpp"

#include <grpcpp/support/error_details.h>
#include <spdlog/spdlog.h>

#include <exception>

#include "db/errors.hpp"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"
#include "study/study_error.hpp"

namespace granular::server {

namespace {

template <class Detail>
grpc::Status with_detail(grpc::StatusCode code, const std::string& message, const Detail& detail) {
  google::rpc::Status status;
  status.set_code(int(code));
  status.set_message(message);
  status.add_details()->PackFrom(detail);
  grpc::Status out;
  grpc::SetErrorDetails(status, &out);
  return out;
}

}  // namespace

grpc::Status invalid_argument(const std::string& field, const std::string& description) {
  google::rpc::BadRequest bad;
  auto* v = bad.add_field_violations();
  v->set_field(field);
  v->set_description(description);
  const std::string message = field.empty() ? description : field + ": " + description;
  return with_detail(grpc::StatusCode::INVALID_ARGUMENT, message, bad);
}

grpc::Status not_found(const std::string& type, const std::string& name) {
  google::rpc::ResourceInfo info;
  info.set_resource_type(type);
  info.set_resource_name(name);
  info.set_description("no " + type + " has this id");
  return with_detail(grpc::StatusCode::NOT_FOUND, type + " " + name + " not found", info);
}

grpc::Status failed_precondition(const std::string& type, const std::string& subject,
                                 const std::string& description) {
  google::rpc::PreconditionFailure failure;
  auto* v = failure.add_violations();
  v->set_type(type);
  v->set_subject(subject);
  v->set_description(description);
  return with_detail(grpc::StatusCode::FAILED_PRECONDITION, description, failure);
}

grpc::Status status_of_current(const std::string& field_prefix) {
  try {
    throw;
  } catch (const StudyError& e) {
    std::string field = field_prefix;
    if (!e.field.empty()) field += (field.empty() ? "" : ".") + e.field;
    return invalid_argument(field, e.what());
  } catch (const std::invalid_argument& e) {
    return invalid_argument("", e.what());
  } catch (const db::NotFound& e) {
    return with_detail(grpc::StatusCode::NOT_FOUND, e.what(), google::rpc::ResourceInfo());
  } catch (const db::LeaseLost& e) {
    return failed_precondition("LEASE", "", e.what());
  } catch (const db::Conflict& e) {
    return failed_precondition("STATE", "", e.what());
  } catch (const db::Busy& e) {
    return grpc::Status(grpc::StatusCode::UNAVAILABLE, e.what());
  } catch (const Unavailable& e) {
    spdlog::warn("{}", e.what());
    return grpc::Status(grpc::StatusCode::UNAVAILABLE, e.what());
  } catch (const std::exception& e) {
    spdlog::error("internal error: {}", e.what());
    return grpc::Status(grpc::StatusCode::INTERNAL, e.what());
  } catch (...) {
    spdlog::error("internal error: unknown exception");
    return grpc::Status(grpc::StatusCode::INTERNAL, "unknown error");
  }
}

}  // namespace granular::server
