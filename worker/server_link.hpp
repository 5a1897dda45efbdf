// The worker's side of WorkerService: every call to the server goes through here.
//
// A worker outlives server restarts: calls that fail with UNAVAILABLE (server down or
// restarting) or DEADLINE_EXCEEDED are retried with a growing pause until they succeed or the
// worker is asked to stop, while the simulation keeps running. Any other failure is thrown as
// RpcError; FAILED_PRECONDITION from the server means this worker no longer holds the run's
// lease and is thrown as LeaseLost.
#pragma once

#include <grpcpp/grpcpp.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "access/channel.hpp"
#include "granular/v1/service.grpc.pb.h"

namespace granular {

class RpcError : public std::runtime_error {
 public:
  RpcError(const std::string& method, const grpc::Status& status);
  std::string call;  // the method, "CompleteRun"
  grpc::StatusCode code;
};

class LeaseLost : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Thrown out of a retry loop when the worker is shutting down.
class Stopping : public std::runtime_error {
 public:
  Stopping() : std::runtime_error("worker stopping") {}
};

class ServerLink {
 public:
  // `stop` is polled between retries; the link never owns it.
  // `security`: TLS and the worker token (access/channel.hpp); none by default.
  ServerLink(const std::string& address, std::string worker_id, const std::atomic<bool>& stop,
             const access::ClientSecurity& security = {});

  const std::string& worker_id() const { return worker_id_; }
  const std::string& address() const { return address_; }

  v1::RegisterWorkerResponse register_worker(int slots, const std::string& host);
  std::optional<v1::RunAssignment> claim();
  v1::HeartbeatResponse heartbeat(const std::string& run_id, const v1::RunProgress& progress);
  v1::HeartbeatResponse report_metrics(const std::string& run_id,
                                       const std::vector<v1::MetricRow>& rows,
                                       const v1::RunProgress& progress);
  // Sends a file as artifact `kind` of the run, in chunks, with its size and SHA-256.
  void upload(const std::string& run_id, const std::string& kind,
              const std::filesystem::path& file);
  // Fetches artifact `kind` into `file` (checked against its SHA-256); false if the server
  // has none.
  bool download(const std::string& run_id, const std::string& kind,
                const std::filesystem::path& file);
  void complete(const std::string& run_id, const v1::RunResult& result);
  // `permanent`: another attempt would fail the same way; the run is FAILED at once.
  void fail(const std::string& run_id, const std::string& error, bool permanent = false);

 private:
  // Runs `call` (which fills a grpc::Status) until it is not a transient failure.
  template <class Call>
  grpc::Status with_retry(const char* name, Call&& call);
  void check(const char* name, const grpc::Status& status);
  // Waits until the server is reachable again, at most `max_wait`.
  void await_server(std::chrono::milliseconds max_wait);

  std::string address_;
  std::string worker_id_;
  const std::atomic<bool>& stop_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::WorkerService::Stub> stub_;
};

}  // namespace granular
