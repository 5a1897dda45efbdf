#include "access/status_names.hpp"

#include <array>

namespace granular::access {

std::string_view status_code_name(grpc::StatusCode code) {
  // Indexed by the code's value, 0 to 16 (grpc/impl/codegen/status_code_enum.h).
  static constexpr std::array<std::string_view, 17> names = {"OK",
                                                             "CANCELLED",
                                                             "UNKNOWN",
                                                             "INVALID_ARGUMENT",
                                                             "DEADLINE_EXCEEDED",
                                                             "NOT_FOUND",
                                                             "ALREADY_EXISTS",
                                                             "PERMISSION_DENIED",
                                                             "RESOURCE_EXHAUSTED",
                                                             "FAILED_PRECONDITION",
                                                             "ABORTED",
                                                             "OUT_OF_RANGE",
                                                             "UNIMPLEMENTED",
                                                             "INTERNAL",
                                                             "UNAVAILABLE",
                                                             "DATA_LOSS",
                                                             "UNAUTHENTICATED"};
  const auto i = static_cast<int>(code);
  if (i < 0 || i >= static_cast<int>(names.size())) return "UNKNOWN";
  return names[static_cast<std::size_t>(i)];
}

}  // namespace granular::access
