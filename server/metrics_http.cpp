#include "server/metrics_http.hpp"

#include <httplib.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <charconv>
#include <chrono>
#include <memory>
#include <stdexcept>

namespace granular::server {

MetricsHttp::MetricsHttp(std::function<std::string()> render)
    : render_(std::move(render)), http_(std::make_unique<httplib::Server>()) {
  http_->Get("/metrics", [this](const httplib::Request&, httplib::Response& res) {
    try {
      res.set_content(render_(), "text/plain; version=0.0.4; charset=utf-8");
    } catch (const std::exception& e) {
      spdlog::error("metrics: {}", e.what());
      res.status = 500;
      res.set_content(std::string("metrics failed: ") + e.what() + "\n", "text/plain");
    }
  });
}

MetricsHttp::~MetricsHttp() {
  http_->stop();
  if (thread_.joinable()) thread_.join();
}

int MetricsHttp::start(const std::string& listen) {
  const auto colon = listen.rfind(':');
  if (colon == std::string::npos)
    throw std::runtime_error("metrics address \"" + listen + "\" is not HOST:PORT");
  std::string host = listen.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']')
    host = host.substr(1, host.size() - 2);
  int port = -1;
  const std::string digits = listen.substr(colon + 1);
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), port);
  if (digits.empty() || ec != std::errc() || end != digits.data() + digits.size())
    throw std::runtime_error("metrics address \"" + listen + "\" has no port number");
  if (port < 0 || port > 65535)
    throw std::runtime_error("metrics port " + std::to_string(port) + " is not in 0..65535");
  if (port == 0)
    port = http_->bind_to_any_port(host);
  else if (!http_->bind_to_port(host, port))
    port = -1;
  if (port <= 0) throw std::runtime_error("cannot listen for metrics on " + listen);
  // stop() is ignored until the listening loop runs, so a destructor called right after
  // start() would wait forever: start() returns only once the loop runs (or has ended).
  auto ended = std::make_shared<std::atomic<bool>>(false);
  thread_ = std::thread([this, ended] {
    http_->listen_after_bind();
    *ended = true;
  });
  while (!http_->is_running() && !*ended)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  return port;
}

}  // namespace granular::server
