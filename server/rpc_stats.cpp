#include "server/rpc_stats.hpp"

#include <algorithm>
#include <chrono>

namespace granular::server {

namespace {

using grpc::experimental::InterceptionHookPoints;

class TimingInterceptor final : public grpc::experimental::Interceptor {
 public:
  TimingInterceptor(grpc::experimental::ServerRpcInfo* info, RpcStats& stats)
      : method_(info->method()), stats_(stats), start_(std::chrono::steady_clock::now()) {}

  // The call is over when gRPC destroys its interceptors.
  ~TimingInterceptor() override {
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    stats_.record(method_, code_, seconds);
  }

  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(InterceptionHookPoints::PRE_SEND_STATUS))
      code_ = static_cast<int>(methods->GetSendStatus().error_code());
    methods->Proceed();
  }

 private:
  std::string method_;
  RpcStats& stats_;
  std::chrono::steady_clock::time_point start_;
  int code_ = static_cast<int>(grpc::StatusCode::CANCELLED);  // no status sent: the client left
};

class TimingFactory final : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  explicit TimingFactory(RpcStats& stats) : stats_(stats) {}
  grpc::experimental::Interceptor* CreateServerInterceptor(
      grpc::experimental::ServerRpcInfo* info) override {
    return new TimingInterceptor(info, stats_);
  }

 private:
  RpcStats& stats_;
};

}  // namespace

void RpcStats::record(const std::string& method, int code, double seconds) {
  const auto bucket = static_cast<std::size_t>(
      std::lower_bound(kBuckets.begin(), kBuckets.end(), seconds) - kBuckets.begin());
  std::lock_guard lock(mutex_);
  Method& m = methods_[method];
  ++m.calls_by_code[code];
  ++m.buckets[bucket];
  m.seconds += seconds;
  ++m.calls;
}

std::map<std::string, RpcStats::Method> RpcStats::snapshot() const {
  std::lock_guard lock(mutex_);
  return methods_;
}

std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>
RpcStats::interceptor_factory() {
  return std::make_unique<TimingFactory>(*this);
}

}  // namespace granular::server
