// Where the client talks to, and how: the server address (flag, then environment, then the
// default), the channel, and the deadline every unary call carries.
#pragma once

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "access/channel.hpp"
#include "granular/v1/service.grpc.pb.h"

namespace granular::client {

inline constexpr std::string_view kDefaultServer = access::kDefaultServer;
inline constexpr const char* kServerEnv = access::kServerEnv;

// access::resolve_server, its refusal as a ClientError (exit code kExitBadRequest).
std::string resolve_address(const std::optional<std::string>& flag, const char* env);

class Connection {
 public:
  // Creates the channel lazily: nothing is dialled until the first call, so a bad address is
  // reported by that call as UNAVAILABLE, with the address (rpc_error.hpp).
  // `security`: TLS and the token (access/channel.hpp); none by default.
  Connection(std::string address, std::chrono::milliseconds unary_timeout,
             const access::ClientSecurity& security = {});

  const std::string& address() const { return address_; }
  std::chrono::milliseconds unary_timeout() const { return unary_timeout_; }
  granular::v1::StudyService::Stub& stub() { return *stub_; }

  // Sets the deadline of a unary call. Streams (WatchStudy) carry none: a study may run for
  // days, and the watch loop handles broken streams itself.
  void prepare_unary(grpc::ClientContext& context) const;

 private:
  std::string address_;
  std::chrono::milliseconds unary_timeout_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<granular::v1::StudyService::Stub> stub_;
};

}  // namespace granular::client
