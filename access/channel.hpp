// The client side of the security model (tokens.hpp): how the programs here (the CLI, the
// worker) dial the server. With a CA file the channel is TLS and checks the server's
// certificate against it; with a token every call carries "authorization: Bearer TOKEN",
// added by a client interceptor, so no call site can forget it.
#pragma once

#include <grpcpp/grpcpp.h>

#include <memory>
#include <optional>
#include <string>
#include <string_view>

namespace granular::access {

// Environment variables the clients read when the flags are not given.
inline constexpr const char* kTokenEnv = "GRANULAR_TOKEN";           // the token itself
inline constexpr const char* kTokenFileEnv = "GRANULAR_TOKEN_FILE";  // a file holding it
inline constexpr const char* kTlsCaEnv = "GRANULAR_TLS_CA";          // the CA certificate file
inline constexpr const char* kServerEnv = "GRANULAR_SERVER";         // the server's address
inline constexpr std::string_view kDefaultServer = "127.0.0.1:50051";

// The server address a program dials: `flag` (its --server) when given and not empty, else
// `env` (getenv(kServerEnv), passed in so tests need not touch the environment) when set and
// not empty, else kDefaultServer. Throws std::invalid_argument for a port of digits outside
// 1..65535, naming where the address came from: gRPC would wrap 99999 to 34463 and dial that.
std::string resolve_server(const std::optional<std::string>& flag, const char* env);

struct ClientSecurity {
  std::string token;   // empty: none sent
  std::string ca_pem;  // the CA certificates (PEM); empty: a plaintext channel
};

// From the flags (a file holding the token, the CA file; empty when not given), else from the
// environment: GRANULAR_TOKEN_FILE or GRANULAR_TOKEN, and GRANULAR_TLS_CA. A token file holds
// the token on its first line (surrounding spaces ignored). Throws std::runtime_error naming a
// file that cannot be read or holds no token.
ClientSecurity client_security(const std::string& token_file, const std::string& ca_file);

// A channel to `target` with `security` and `args`. Throws std::runtime_error for a token
// without TLS to a target that is not loopback (the token would cross the network in clear).
std::shared_ptr<grpc::Channel> make_channel(const std::string& target,
                                            const ClientSecurity& security,
                                            const grpc::ChannelArguments& args);

}  // namespace granular::access
