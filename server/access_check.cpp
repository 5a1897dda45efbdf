#include "server/access_check.hpp"

#include <string>

namespace granular::server {

grpc::Status AccessCheck::require_any(const grpc::ServerContext* context,
                                      std::initializer_list<access::Role> roles,
                                      const char* method) const {
  if (tokens_ == nullptr || tokens_->empty()) return grpc::Status::OK;
  const auto& metadata = context->client_metadata();
  const auto it = metadata.find("authorization");
  if (it == metadata.end())
    return grpc::Status(
        grpc::StatusCode::UNAUTHENTICATED,
        std::string(method) + " needs a token: this server takes \"authorization: Bearer TOKEN\"");
  const std::string_view value(it->second.data(), it->second.size());
  const std::optional<std::string_view> token = access::bearer_token(value);
  if (!token)
    return grpc::Status(grpc::StatusCode::UNAUTHENTICATED,
                        std::string(method) + ": the authorization header is not \"Bearer TOKEN\"");
  const std::optional<access::Role> role = tokens_->role_of(*token);
  if (!role)
    return grpc::Status(grpc::StatusCode::UNAUTHENTICATED,
                        std::string(method) + ": the token is not one this server knows");
  std::string wanted;
  for (const access::Role needed : roles) {
    if (access::allows(*role, needed)) return grpc::Status::OK;
    wanted += std::string(wanted.empty() ? "" : " or ") + access::role_name(needed);
  }
  return grpc::Status(grpc::StatusCode::PERMISSION_DENIED, std::string(method) + " needs a " +
                                                               wanted + " token; this one is a " +
                                                               access::role_name(*role) + " token");
}

}  // namespace granular::server
