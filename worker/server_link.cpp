#include "worker/server_link.hpp"

#include <grpcpp/generic/generic_stub.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <future>
#include <thread>

#include "study/sha256.hpp"

namespace granular {

namespace {

using namespace std::chrono_literals;

constexpr std::size_t kChunkBytes = 1 << 20;  // the proto's limit per chunk
constexpr auto kCallDeadline = 30s;
constexpr auto kTransferDeadline = 10min;
// The longest pause between retries: `stop` is seen at least this often, and a worker is back at
// most this long after its server.
constexpr auto kMaxRetryPause = 2s;

std::unique_ptr<grpc::ClientContext> context(std::chrono::seconds deadline) {
  auto ctx = std::make_unique<grpc::ClientContext>();
  ctx->set_deadline(std::chrono::system_clock::now() + deadline);
  return ctx;
}

// The server's bound on a failure's text (server/worker_service.cpp). A longer text is cut at
// a UTF-8 character boundary, saying how much was cut; the whole text is in the worker's log.
constexpr std::size_t kMaxErrorBytes = 16384;

std::string bounded_error(const std::string& error) {
  if (error.size() <= kMaxErrorBytes) return error;
  const std::string note = " [... " + std::to_string(error.size()) + " bytes in all]";
  std::size_t keep = kMaxErrorBytes - note.size();
  while (keep > 0 && (static_cast<unsigned char>(error[keep]) & 0xC0) == 0x80)
    --keep;  // not inside a character
  return error.substr(0, keep) + note;
}

bool transient(const grpc::Status& s) {
  return s.error_code() == grpc::StatusCode::UNAVAILABLE ||
         s.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED;
}

}  // namespace

RpcError::RpcError(const std::string& method, const grpc::Status& status)
    : std::runtime_error(method + ": " + status.error_message() + " (gRPC code " +
                         std::to_string(int(status.error_code())) + ")"),
      call(method),
      code(status.error_code()) {}

ServerLink::ServerLink(const std::string& address, std::string worker_id,
                       const std::atomic<bool>& stop, const access::ClientSecurity& security)
    : address_(address), worker_id_(std::move(worker_id)), stop_(stop) {
  grpc::ChannelArguments args;
  // Artifacts travel in 1 MiB chunks; leave room for the framing.
  args.SetMaxReceiveMessageSize(4 << 20);
  args.SetMaxSendMessageSize(4 << 20);
  // gRPC's reconnect backoff grows to two minutes by default, and a wait-for-ready call does not
  // cut it short: a worker whose server was down for ten seconds would come back seconds after
  // the restarted server had renewed the leases in flight for one lease period only, and lose
  // them. A backoff capped at a second keeps the worker within about a second of its server; a
  // worker retries one host, so the extra connection attempts cost nothing.
  args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, 250);
  args.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, 250);
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 1000);
  channel_ = access::make_channel(address, security, args);
  stub_ = v1::WorkerService::NewStub(channel_);
}

template <class Call>
grpc::Status ServerLink::with_retry(const char* name, Call&& call) {
  auto pause = 200ms;
  bool warned = false;
  for (;;) {
    grpc::Status status = call();
    if (!transient(status)) {
      if (warned) spdlog::info("server {} reachable again", address_);
      return status;
    }
    if (stop_) throw Stopping();
    if (!warned) {
      spdlog::warn("{}: server {} unavailable ({}); retrying", name, address_,
                   status.error_message());
      warned = true;
    }
    // The pause is spent getting the channel connected again, so the retry finds it ready.
    const auto retry_at = std::chrono::steady_clock::now() + pause;
    await_server(pause);
    std::this_thread::sleep_until(retry_at);
    pause = std::min<std::chrono::milliseconds>(pause * 2, kMaxRetryPause);
  }
}

// A fail-fast call on a channel in TRANSIENT_FAILURE neither waits nor makes an idle channel try
// to reconnect. A wait-for-ready call does make it connect (after the reconnect backoff, capped
// in the constructor), and returns as soon as it has; the
// health check is the cheapest such call (its answer does not matter, UNIMPLEMENTED included).
void ServerLink::await_server(std::chrono::milliseconds max_wait) {
  grpc::GenericStub generic(channel_);
  grpc::ClientContext ctx;
  ctx.set_wait_for_ready(true);
  ctx.set_deadline(std::chrono::system_clock::now() + max_wait);
  grpc::Slice empty(std::string{});
  grpc::ByteBuffer request(&empty, 1), response;
  std::promise<void> done;
  generic.UnaryCall(&ctx, "/grpc.health.v1.Health/Check", grpc::StubOptions(), &request, &response,
                    [&done](const grpc::Status&) { done.set_value(); });
  done.get_future().wait();
}

void ServerLink::check(const char* name, const grpc::Status& status) {
  if (status.ok()) return;
  if (status.error_code() == grpc::StatusCode::FAILED_PRECONDITION)
    throw LeaseLost(std::string(name) + ": " + status.error_message());
  throw RpcError(name, status);
}

v1::RegisterWorkerResponse ServerLink::register_worker(int slots, const std::string& host) {
  v1::RegisterWorkerRequest req;
  req.set_worker_id(worker_id_);
  req.set_host(host);
  req.set_slots(slots);
  req.set_software_version(GRANULAR_VERSION);
  v1::RegisterWorkerResponse resp;
  check("RegisterWorker", with_retry("RegisterWorker", [&] {
          auto ctx = context(kCallDeadline);
          // The first call waits for the server to come up instead of failing at once.
          ctx->set_wait_for_ready(true);
          return stub_->RegisterWorker(ctx.get(), req, &resp);
        }));
  return resp;
}

std::optional<v1::RunAssignment> ServerLink::claim() {
  v1::ClaimRunRequest req;
  req.set_worker_id(worker_id_);
  v1::ClaimRunResponse resp;
  check("ClaimRun", with_retry("ClaimRun", [&] {
          auto ctx = context(kCallDeadline);
          return stub_->ClaimRun(ctx.get(), req, &resp);
        }));
  if (!resp.has_run()) return std::nullopt;
  return resp.run();
}

v1::HeartbeatResponse ServerLink::heartbeat(const std::string& run_id,
                                            const v1::RunProgress& progress) {
  v1::HeartbeatRequest req;
  req.set_worker_id(worker_id_);
  req.set_run_id(run_id);
  *req.mutable_progress() = progress;
  v1::HeartbeatResponse resp;
  check("Heartbeat", with_retry("Heartbeat", [&] {
          auto ctx = context(kCallDeadline);
          return stub_->Heartbeat(ctx.get(), req, &resp);
        }));
  return resp;
}

v1::HeartbeatResponse ServerLink::report_metrics(const std::string& run_id,
                                                 const std::vector<v1::MetricRow>& rows,
                                                 const v1::RunProgress& progress) {
  v1::ReportMetricsRequest req;
  req.set_worker_id(worker_id_);
  req.set_run_id(run_id);
  for (const v1::MetricRow& r : rows)
    *req.add_rows() = r;
  *req.mutable_progress() = progress;
  v1::HeartbeatResponse resp;
  check("ReportMetrics", with_retry("ReportMetrics", [&] {
          auto ctx = context(kCallDeadline);
          return stub_->ReportMetrics(ctx.get(), req, &resp);
        }));
  return resp;
}

void ServerLink::upload(const std::string& run_id, const std::string& kind,
                        const std::filesystem::path& file) {
  const std::string digest = sha256_file(file);
  const auto size = static_cast<std::int64_t>(std::filesystem::file_size(file));
  v1::UploadArtifactResponse resp;
  const grpc::Status status = with_retry("UploadArtifact", [&] {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw std::runtime_error("upload: cannot read " + file.string());
    auto ctx = context(std::chrono::duration_cast<std::chrono::seconds>(kTransferDeadline));
    auto writer = stub_->UploadArtifact(ctx.get(), &resp);
    v1::ArtifactChunk chunk;
    v1::ArtifactHeader* h = chunk.mutable_header();
    h->set_worker_id(worker_id_);
    h->set_run_id(run_id);
    h->set_kind(kind);
    h->set_size(size);
    h->set_sha256(digest);
    bool ok = writer->Write(chunk);
    std::string buffer(kChunkBytes, '\0');
    while (ok && in) {
      in.read(buffer.data(), std::streamsize(buffer.size()));
      const auto got = static_cast<std::size_t>(in.gcount());
      if (got == 0) break;
      chunk.Clear();
      chunk.set_data(buffer.data(), got);
      ok = writer->Write(chunk);
    }
    writer->WritesDone();
    return writer->Finish();
  });
  check("UploadArtifact", status);
  if (resp.sha256() != digest)
    throw std::runtime_error("upload of " + file.string() + ": the server stored digest " +
                             resp.sha256() + ", expected " + digest);
}

bool ServerLink::download(const std::string& run_id, const std::string& kind,
                          const std::filesystem::path& file) {
  v1::DownloadArtifactRequest req;
  req.set_worker_id(worker_id_);
  req.set_run_id(run_id);
  req.set_kind(kind);
  const std::filesystem::path part = file.string() + ".part";
  std::string expected;
  std::int64_t expected_size = -1;
  const grpc::Status status = with_retry("DownloadArtifact", [&] {
    std::ofstream out(part, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("download: cannot write " + part.string());
    auto ctx = context(std::chrono::duration_cast<std::chrono::seconds>(kTransferDeadline));
    auto reader = stub_->DownloadArtifact(ctx.get(), req);
    v1::ArtifactChunk chunk;
    while (reader->Read(&chunk)) {
      if (chunk.has_header()) {
        expected = chunk.header().sha256();
        expected_size = chunk.header().size();
      } else {
        out.write(chunk.data().data(), std::streamsize(chunk.data().size()));
      }
    }
    return reader->Finish();
  });
  if (status.error_code() == grpc::StatusCode::NOT_FOUND) {
    std::filesystem::remove(part);
    return false;
  }
  check("DownloadArtifact", status);
  const std::string got = sha256_file(part);
  if (got != expected || std::int64_t(std::filesystem::file_size(part)) != expected_size)
    throw std::runtime_error("download of " + kind + " of " + run_id + ": checksum mismatch (got " +
                             got + ", expected " + expected + ")");
  std::filesystem::rename(part, file);
  return true;
}

void ServerLink::complete(const std::string& run_id, const v1::RunResult& result) {
  v1::CompleteRunRequest req;
  req.set_worker_id(worker_id_);
  req.set_run_id(run_id);
  *req.mutable_result() = result;
  v1::CompleteRunResponse resp;
  check("CompleteRun", with_retry("CompleteRun", [&] {
          auto ctx = context(kCallDeadline);
          return stub_->CompleteRun(ctx.get(), req, &resp);
        }));
}

void ServerLink::fail(const std::string& run_id, const std::string& error, bool permanent) {
  v1::FailRunRequest req;
  req.set_worker_id(worker_id_);
  req.set_run_id(run_id);
  if (error.size() > kMaxErrorBytes)
    spdlog::warn("run {}: the failure's whole text, cut for the server: {}", run_id, error);
  req.set_error(bounded_error(error));
  req.set_permanent(permanent);
  v1::CompleteRunResponse resp;
  check("FailRun", with_retry("FailRun", [&] {
          auto ctx = context(kCallDeadline);
          return stub_->FailRun(ctx.get(), req, &resp);
        }));
}

}  // namespace granular
