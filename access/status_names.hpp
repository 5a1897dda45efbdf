// The canonical names of gRPC's status codes ("INVALID_ARGUMENT", "NOT_FOUND", ...), shared by
// the CLI's error messages (client/rpc_error.cpp) and the server's metrics (server/metrics.cpp).
#pragma once

#include <grpcpp/support/status.h>

#include <string_view>

namespace granular::access {

// "UNKNOWN" for a value outside gRPC's 0 to 16.
std::string_view status_code_name(grpc::StatusCode code);

}  // namespace granular::access
