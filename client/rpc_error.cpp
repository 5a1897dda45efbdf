#include "client/rpc_error.hpp"

#include <sstream>

#include "access/status_names.hpp"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"

namespace granular::client {

void check(const grpc::Status& status) {
  if (!status.ok()) throw RpcError(status);
}

int exit_code_for(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return 0;
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::NOT_FOUND:
      return kExitBadRequest;
    case grpc::StatusCode::UNAVAILABLE:
      return kExitUnavailable;
    case grpc::StatusCode::UNAUTHENTICATED:
    case grpc::StatusCode::PERMISSION_DENIED:
      return kExitDenied;
    default:
      return kExitFailure;
  }
}

std::string render_status(const grpc::Status& status, std::string_view address) {
  google::rpc::Status rich;
  const bool has_rich =
      !status.error_details().empty() && rich.ParseFromString(status.error_details());
  std::string message = status.error_message();
  // A server may put its text only in the rich status; show it rather than nothing.
  if (message.empty() && has_rich) message = rich.message();

  std::ostringstream out;
  out << "error: " << access::status_code_name(status.error_code());
  if (!message.empty()) out << ": " << message;
  out << '\n';

  if (has_rich) {
    for (const google::protobuf::Any& detail : rich.details()) {
      google::rpc::BadRequest bad;
      google::rpc::ResourceInfo resource;
      google::rpc::PreconditionFailure precondition;
      if (detail.UnpackTo(&bad)) {
        for (const auto& v : bad.field_violations())
          out << "  field " << v.field() << ": " << v.description() << '\n';
      } else if (detail.UnpackTo(&resource)) {
        out << "  " << resource.resource_type() << ' ' << resource.resource_name() << " not found";
        if (!resource.description().empty()) out << ": " << resource.description();
        out << '\n';
      } else if (detail.UnpackTo(&precondition)) {
        for (const auto& v : precondition.violations())
          out << "  " << v.type() << ' ' << v.subject() << ": " << v.description() << '\n';
      }
    }
  }

  if (status.error_code() == grpc::StatusCode::UNAVAILABLE)
    out << "  cannot reach the server at " << address << " (set with --server or "
        << "GRANULAR_SERVER)\n";
  else if (status.error_code() == grpc::StatusCode::UNAUTHENTICATED)
    out << "  the server at " << address << " needs a token: --token-file FILE, or "
        << "GRANULAR_TOKEN_FILE or GRANULAR_TOKEN\n";
  else if (status.error_code() == grpc::StatusCode::PERMISSION_DENIED)
    out << "  this token's role may not do that (docs/service.md, \"Security\")\n";
  else if (status.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED)
    out << "  no answer from " << address << " in time (raise --timeout)\n";
  return out.str();
}

}  // namespace granular::client
