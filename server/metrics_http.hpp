// The HTTP endpoint of the server's metrics: GET /metrics answers the text that `render`
// makes at that moment (server/metrics.hpp), on its own thread, apart from the gRPC port.
#pragma once

#include <functional>
#include <string>

#include "http/listener.hpp"

namespace granular::server {

class MetricsHttp {
 public:
  explicit MetricsHttp(std::function<std::string()> render);
  MetricsHttp(const MetricsHttp&) = delete;
  MetricsHttp& operator=(const MetricsHttp&) = delete;

  // Listens on "HOST:PORT" (port 0: any free one) and returns the port; std::runtime_error
  // naming the address when it cannot be bound.
  int start(const std::string& listen) { return listener_.start(listen, "metrics"); }

 private:
  std::function<std::string()> render_;
  http::Listener listener_{4};
};

}  // namespace granular::server
