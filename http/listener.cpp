#include "http/listener.hpp"

#include <httplib.h>

#include <atomic>
#include <charconv>
#include <chrono>
#include <stdexcept>

namespace granular::http {

HostPort parse_host_port(const std::string& text, std::string_view what) {
  const std::string name(what);
  const auto colon = text.rfind(':');
  if (colon == std::string::npos)
    throw std::runtime_error(name + " address \"" + text + "\" is not HOST:PORT");
  HostPort out;
  out.host = text.substr(0, colon);
  if (out.host.size() > 2 && out.host.front() == '[' && out.host.back() == ']')
    out.host = out.host.substr(1, out.host.size() - 2);
  const std::string digits = text.substr(colon + 1);
  int port = -1;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), port);
  if (digits.empty() || ec != std::errc() || end != digits.data() + digits.size())
    throw std::runtime_error(name + " address \"" + text + "\" has no port number");
  if (port < 0 || port > 65535)
    throw std::runtime_error(name + " port " + std::to_string(port) + " is not in 0..65535");
  out.port = port;
  return out;
}

Listener::Listener(int threads) : http_(std::make_unique<httplib::Server>()) {
  const auto count = static_cast<std::size_t>(threads < 1 ? 1 : threads);
  http_->new_task_queue = [count] { return new httplib::ThreadPool(count); };
}

Listener::~Listener() {
  stop();
}

void Listener::stop() {
  http_->stop();
  if (thread_.joinable()) thread_.join();
}

int Listener::start(const std::string& listen, std::string_view what) {
  const HostPort address = parse_host_port(listen, what);
  int port = address.port;
  if (port == 0)
    port = http_->bind_to_any_port(address.host);
  else if (!http_->bind_to_port(address.host, port))
    port = -1;
  if (port <= 0)
    throw std::runtime_error("cannot listen for " + std::string(what) + " on " + listen);
  // stop() is ignored until the listening loop runs, so a destructor called right after
  // start() would wait forever: start() returns only once the loop runs (or has ended).
  auto ended = std::make_shared<std::atomic<bool>>(false);
  thread_ = std::thread([this, ended] {
    http_->listen_after_bind();
    *ended = true;
  });
  while (!http_->is_running() && !*ended)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  if (!http_->is_running()) {
    thread_.join();
    throw std::runtime_error("cannot serve " + std::string(what) + " on " + listen);
  }
  return port;
}

}  // namespace granular::http
