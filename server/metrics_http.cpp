#include "server/metrics_http.hpp"

#include <httplib.h>
#include <spdlog/spdlog.h>

#include <utility>

namespace granular::server {

MetricsHttp::MetricsHttp(std::function<std::string()> render) : render_(std::move(render)) {
  listener_.server().Get("/metrics", [this](const httplib::Request&, httplib::Response& res) {
    try {
      res.set_content(render_(), "text/plain; version=0.0.4; charset=utf-8");
    } catch (const std::exception& e) {
      spdlog::error("metrics: {}", e.what());
      res.status = 500;
      res.set_content(std::string("metrics failed: ") + e.what() + "\n", "text/plain");
    }
  });
}

}  // namespace granular::server
