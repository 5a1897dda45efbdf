// The per-call check of the security model (access/tokens.hpp), the first thing every handler
// of StudyService and WorkerService does. It is a call rather than a gRPC server interceptor
// because a C++ server interceptor cannot end a call with a status of its own; so that no
// method is left open, tests/integration/access_roles_test.cpp calls every method of both services
// without a token, with a token of the wrong role and with the right one.
#pragma once

#include <grpcpp/grpcpp.h>

#include <initializer_list>

#include "access/tokens.hpp"

namespace granular::server {

class AccessCheck {
 public:
  // No table, or an empty one: every call is allowed (a loopback server without --tokens).
  constexpr explicit AccessCheck(const access::TokenTable* tokens = nullptr) : tokens_(tokens) {}

  // OK when the call's bearer token grants `needed`; UNAUTHENTICATED when it carries no token
  // or an unknown one, PERMISSION_DENIED when its role does not allow `method`.
  grpc::Status require(const grpc::ServerContext* context, access::Role needed,
                       const char* method) const {
    return require_any(context, {needed}, method);
  }
  // The same for a method that any of `roles` may call.
  grpc::Status require_any(const grpc::ServerContext* context,
                           std::initializer_list<access::Role> roles, const char* method) const;

 private:
  const access::TokenTable* tokens_;
};

// Every call allowed: the services' check until they are given another.
inline constexpr AccessCheck kOpenAccess{};

}  // namespace granular::server
