// granular-dashboard: web pages over the studies a granular-server keeps (docs/dashboard.md).
// Everything is read through the server's public StudyService, so the dashboard may run on any
// host that reaches the server, with the same token and TLS options as the CLI.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include "access/channel.hpp"
#include "access/server_security.hpp"
#include "dashboard/metrics_scrape.hpp"
#include "dashboard/routes.hpp"
#include "dashboard/study_reader.hpp"
#include "http/listener.hpp"

namespace {

namespace fs = std::filesystem;
using namespace granular;
using namespace std::chrono_literals;

std::atomic<bool> g_stop{false};

// HTTP threads: each open event stream holds one (RouteOptions::max_streams).
constexpr int kThreads = 32;

void on_signal(int) {
  g_stop = true;
}

struct Args {
  std::string server;
  std::string listen = "127.0.0.1:8080";
  std::string port_file;
  std::string metrics;
  std::string token_file, tls_ca;
  double timeout_seconds = 30.0;
  bool insecure = false;
};

int serve(const Args& a) {
  // The pages show every study the dashboard's token may read, and the dashboard has no login
  // of its own: beyond loopback only when the operator says so.
  if (!access::is_loopback(a.listen) && !a.insecure) {
    spdlog::error(
        "refusing to serve the dashboard on {}: it is not a loopback address, and the "
        "dashboard has no login of its own (give --insecure to serve it there anyway)",
        a.listen);
    return 2;
  }
  std::string address;
  access::ClientSecurity security;
  try {
    address = access::resolve_server(a.server, std::getenv(access::kServerEnv));
    security = access::client_security(a.token_file, a.tls_ca);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 2;
  }
  const auto timeout = std::chrono::milliseconds(static_cast<long>(a.timeout_seconds * 1000));
  std::unique_ptr<dashboard::StudyReader> reader;
  try {
    reader = std::make_unique<dashboard::StudyReader>(address, security, timeout);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 2;
  }
  const dashboard::MetricsScrape metrics(a.metrics);
  std::string host;
  try {
    if (metrics.configured()) http::parse_host_port(a.metrics, "metrics");
    host = http::parse_host_port(a.listen, "dashboard").host;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 2;
  }

  http::Listener listener(kThreads);
  std::atomic<int> open_streams{0};
  dashboard::RouteOptions options;
  options.stopping = &g_stop;
  options.open_streams = &open_streams;
  options.max_streams = kThreads - 8;  // the rest keep answering pages and reads
  options.check_host = !a.insecure;
  options.listen_host = host.find(':') != std::string::npos ? "[" + host + "]" : host;
  std::transform(options.listen_host.begin(), options.listen_host.end(),
                 options.listen_host.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  dashboard::add_routes(listener.server(), *reader, metrics, options);
  int port = 0;
  try {
    port = listener.start(a.listen, "dashboard");
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
  spdlog::info("granular-dashboard {} on http://{}:{}/ reading granular-server at {}{}",
               GRANULAR_VERSION, options.listen_host, port, address,
               metrics.configured() ? ", metrics from http://" + a.metrics + "/metrics" : "");
  if (!a.port_file.empty()) {
    const fs::path tmp = a.port_file + ".tmp";
    std::ofstream(tmp) << port << "\n";
    fs::rename(tmp, a.port_file);
  }
  while (!g_stop)
    std::this_thread::sleep_for(100ms);
  spdlog::info("stopping");
  listener.stop();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"granular-dashboard: web pages over the studies of a granular-server"};
  Args a;
  app.add_option("--server", a.server,
                 "granular-server to read from, HOST:PORT (default: $GRANULAR_SERVER, else "
                 "127.0.0.1:50051)");
  app.add_option("--listen", a.listen, "Address of the web pages, HOST:PORT (port 0: any free)")
      ->capture_default_str();
  app.add_option("--port-file", a.port_file,
                 "Write the port listened on to this file once serving");
  app.add_option("--metrics", a.metrics,
                 "The server's metrics endpoint, HOST:PORT (its --metrics-listen), shown on "
                 "the status page");
  app.add_option("--token-file", a.token_file,
                 "File holding a reader token (default: $GRANULAR_TOKEN_FILE, or the token in "
                 "$GRANULAR_TOKEN)");
  app.add_option("--tls-ca", a.tls_ca,
                 "CA certificate (PEM) to check the server's TLS certificate (default: "
                 "$GRANULAR_TLS_CA)");
  app.add_option("--timeout", a.timeout_seconds, "Deadline of each read from the server, s")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 3600.0));
  app.add_flag("--insecure", a.insecure,
               "Serve beyond loopback (anyone reaching the port sees every study the token may "
               "read)");
  CLI11_PARSE(app, argc, argv);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGPIPE, SIG_IGN);
  return serve(a);
}
