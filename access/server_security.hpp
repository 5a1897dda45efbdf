// The server side of the security model (tokens.hpp): its credentials, and what it refuses to
// start with. Listening on loopback (127.0.0.0/8, ::1, localhost) may go without TLS and
// tokens; any other address needs both, unless the operator says --insecure.
#pragma once

#include <grpcpp/grpcpp.h>

#include <memory>
#include <string>
#include <string_view>

namespace granular::access {

// Whether the host of a listen address "HOST:PORT" is a loopback one.
bool is_loopback(std::string_view listen_address);

// TLS credentials from a certificate chain and its private key (PEM files), or plaintext
// credentials when both are empty. Throws std::runtime_error naming a file that cannot be read,
// or when only one of the two is given.
std::shared_ptr<grpc::ServerCredentials> server_credentials(const std::string& cert_file,
                                                            const std::string& key_file);

// Why the server must not start with these settings ("" when it may): a non-loopback address
// without TLS or without tokens, unless `insecure`.
std::string refusal_to_listen(std::string_view listen_address, bool tls, bool tokens,
                              bool insecure);

}  // namespace granular::access
