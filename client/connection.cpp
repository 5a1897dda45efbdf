#include "client/connection.hpp"

#include <string>
#include <utility>

#include "client/rpc_error.hpp"

namespace granular::client {

namespace {

// A page of series (up to 100000 rows of 18 numbers) or a large picture exceeds gRPC's
// default 4 MiB receive limit; the server bounds what it sends, so the client only needs a
// generous ceiling.
constexpr int kMaxReceiveBytes = 256 * 1024 * 1024;

// gRPC backs off up to 120 s between attempts to reach a server that went away; `watch` waits
// for a restarting server and should see it back within seconds, not minutes.
constexpr int kMaxReconnectBackoffMs = 5000;

}  // namespace

std::string resolve_address(const std::optional<std::string>& flag, const char* env) {
  try {
    return access::resolve_server(flag, env);
  } catch (const std::invalid_argument& e) {
    throw ClientError(kExitBadRequest, e.what());
  }
}

Connection::Connection(std::string address, std::chrono::milliseconds unary_timeout,
                       const access::ClientSecurity& security)
    : address_(std::move(address)), unary_timeout_(unary_timeout) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(kMaxReceiveBytes);
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, kMaxReconnectBackoffMs);
  channel_ = access::make_channel(address_, security, args);
  stub_ = granular::v1::StudyService::NewStub(channel_);
}

void Connection::prepare_unary(grpc::ClientContext& context) const {
  context.set_deadline(std::chrono::system_clock::now() + unary_timeout_);
}

}  // namespace granular::client
