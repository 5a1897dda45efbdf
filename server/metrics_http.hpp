// The HTTP endpoint of the server's metrics: GET /metrics answers the text that `render`
// makes at that moment (server/metrics.hpp), on its own thread, apart from the gRPC port.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <thread>

namespace httplib {
class Server;
}

namespace granular::server {

class MetricsHttp {
 public:
  explicit MetricsHttp(std::function<std::string()> render);
  ~MetricsHttp();  // stops serving
  MetricsHttp(const MetricsHttp&) = delete;
  MetricsHttp& operator=(const MetricsHttp&) = delete;

  // Listens on "HOST:PORT" (port 0: any free one) and returns the port; std::runtime_error
  // naming the address when it cannot be bound.
  int start(const std::string& listen);

 private:
  std::function<std::string()> render_;
  std::unique_ptr<httplib::Server> http_;
  std::thread thread_;
};

}  // namespace granular::server
