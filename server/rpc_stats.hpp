// Counts and latencies of the calls the server answers, by method and status code, for its
// metrics (server/metrics.hpp). A gRPC server interceptor times every call from its arrival to
// the end of its answer; streams (WatchStudy, uploads) are timed the same way, to their end.
#pragma once

#include <grpcpp/support/server_interceptor.h>

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace granular::server {

class RpcStats {
 public:
  // Upper bounds (seconds) of the latency histogram's buckets; +Inf follows.
  static constexpr std::array<double, 12> kBuckets = {0.001, 0.0025, 0.005, 0.01, 0.025, 0.05,
                                                      0.1,   0.25,   0.5,   1.0,  2.5,   10.0};

  struct Method {
    std::map<int, std::int64_t> calls_by_code;                // grpc::StatusCode -> calls
    std::array<std::int64_t, kBuckets.size() + 1> buckets{};  // non-cumulative, last is +Inf
    double seconds = 0.0;
    std::int64_t calls = 0;
  };

  void record(const std::string& method, int code, double seconds);
  // A copy, by method name.
  std::map<std::string, Method> snapshot() const;

  // The interceptor factory to give grpc::ServerBuilder::experimental().SetInterceptorCreators.
  std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> interceptor_factory();

 private:
  mutable std::mutex mutex_;
  std::map<std::string, Method> methods_;
};

}  // namespace granular::server
