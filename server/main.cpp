// granular-server: the study service (docs/service.md). Keeps studies, the run queue and
// results in DATA/granular.db (SQLite) and the runs' files in DATA/artifacts; clients use
// StudyService, workers WorkerService, both on one address (loopback unless told otherwise).
// gRPC health checking and server reflection are on, so grpc_health_probe and grpcurl work.
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <spdlog/cfg/env.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include "access/server_security.hpp"
#include "access/tokens.hpp"
#include "db/store.hpp"
#include "server/access_check.hpp"
#include "server/archive_verifier.hpp"
#include "server/artifact_store.hpp"
#include "server/clock.hpp"
#include "server/metrics.hpp"
#include "server/metrics_http.hpp"
#include "server/progress_board.hpp"
#include "server/rpc_stats.hpp"
#include "server/study_service.hpp"
#include "server/worker_service.hpp"

namespace {

namespace fs = std::filesystem;
using namespace granular;
using namespace std::chrono_literals;

std::atomic<bool> g_stop{false};

void on_signal(int) {
  g_stop = true;
}

struct Args {
  std::string listen = "127.0.0.1:50051";
  std::string data;
  std::string port_file;
  double lease_seconds = 30.0;
  double heartbeat_seconds = 5.0;
  int max_attempts = 3;
  double stuck_seconds = 5.0;
  std::string metrics_listen, metrics_port_file;
  std::string tls_cert, tls_key, tokens;
  bool insecure = false;
};

int serve(const Args& a) {
  // Who may call (access/): tokens from the file, TLS from the certificate and key; checked
  // before the store is opened, so a server that refuses to start changes nothing.
  const access::TokenTable tokens =
      a.tokens.empty() ? access::TokenTable() : access::TokenTable::load(a.tokens);
  const std::shared_ptr<grpc::ServerCredentials> credentials =
      access::server_credentials(a.tls_cert, a.tls_key);
  const bool tls = !a.tls_cert.empty();
  if (const std::string refusal =
          access::refusal_to_listen(a.listen, tls, !tokens.empty(), a.insecure);
      !refusal.empty()) {
    spdlog::error("{}", refusal);
    return 2;
  }
  const fs::path data(a.data);
  fs::create_directories(data);
  db::Store store(data / "granular.db");
  server::ArtifactStore artifacts(data / "artifacts");
  server::ProgressBoard board;
  server::LeaseSettings lease;
  lease.lease = std::chrono::milliseconds(std::llround(a.lease_seconds * 1000));
  lease.heartbeat = std::chrono::milliseconds(std::llround(a.heartbeat_seconds * 1000));
  server::ServiceLimits limits;
  limits.max_attempts = a.max_attempts;
  // Runs that were RUNNING when the server went down get a fresh lease, so their workers
  // (which retry while it is away) carry on instead of losing the run to an expiry that
  // happened while nobody could heartbeat.
  if (int n = store.extend_running_leases(lease.lease.count(), server::now_ms()); n > 0)
    spdlog::info("renewed the leases of {} run(s) in flight before the restart", n);

  const server::AccessCheck access_check(&tokens);
  server::StudyServiceImpl studies(store, artifacts, board, limits);
  server::WorkerServiceImpl workers(store, artifacts, board, lease);
  studies.set_access(access_check);
  workers.set_access(access_check);
  // Uploaded archives are read in a child process of this program (server/archive_verifier.hpp).
  // /proc/self/exe, not the path it names: the running program, even once an upgrade has
  // replaced or removed its file.
  // The check and the wait for a free checker stay within the lease the server renews just
  // before them (server/worker_service.cpp), so no worker loses its run to a slow check.
  const auto lease_s = std::chrono::duration_cast<std::chrono::seconds>(lease.lease);
  workers.set_archive_verifier(server::child_process_verifier(
      "/proc/self/exe", std::max(lease_s / 2, std::chrono::seconds(5)), 2,
      std::max(lease_s / 4, std::chrono::seconds(1))));
  // The metrics endpoint is refused beyond loopback unless --insecure: it names studies, runs
  // and workers, and has neither TLS nor tokens (put a proxy in front to publish it).
  if (!a.metrics_listen.empty() && !access::is_loopback(a.metrics_listen) && !a.insecure) {
    spdlog::error(
        "refusing to serve metrics on {}: it is not a loopback address, and /metrics "
        "has no TLS or tokens (give --insecure to serve it there anyway)",
        a.metrics_listen);
    return 2;
  }
  server::RpcStats rpc_stats;
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  int port = 0;
  // No SO_REUSEPORT: with it, gRPC binds port 0 twice (two free ports, one never reported), and
  // a second server could share a port already in use instead of failing to start.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  builder.AddListeningPort(a.listen, credentials, &port);
  // Requests beyond this are refused by gRPC (RESOURCE_EXHAUSTED); a study's own limit is
  // smaller and named (study_json). Artifact chunks are 1 MiB.
  builder.SetMaxReceiveMessageSize(4 << 20);
  builder.RegisterService(&studies);
  builder.RegisterService(&workers);
  std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> interceptors;
  interceptors.push_back(rpc_stats.interceptor_factory());
  builder.experimental().SetInterceptorCreators(std::move(interceptors));
  // /metrics (server/metrics.hpp), bound before the gRPC port so that a server that cannot
  // serve it exits before it has announced anything. The store's gauges come from its reader
  // connection, so a scrape answers even while a write holds the store.
  std::unique_ptr<server::MetricsHttp> metrics;
  if (!a.metrics_listen.empty()) {
    metrics = std::make_unique<server::MetricsHttp>([&] {
      return server::metrics_text(
          server::gather_metrics(store, board, rpc_stats, lease.lease, lease.heartbeat, data));
    });
    const int metrics_port = metrics->start(a.metrics_listen);
    spdlog::info("metrics on http://{}:{}/metrics",
                 a.metrics_listen.substr(0, a.metrics_listen.rfind(':')), metrics_port);
    if (!a.metrics_port_file.empty()) {
      const fs::path tmp = a.metrics_port_file + ".tmp";
      std::ofstream(tmp) << metrics_port << "\n";
      fs::rename(tmp, a.metrics_port_file);
    }
  }
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server || port == 0) {
    spdlog::error("cannot listen on {}", a.listen);
    return 1;
  }
  const std::string host = a.listen.substr(0, a.listen.rfind(':'));
  spdlog::info("security: {}, {}", tls ? "TLS" : "no TLS",
               tokens.empty() ? std::string("no tokens (every call allowed)")
                              : std::to_string(tokens.size()) + " token(s) from " + a.tokens);
  spdlog::info("granular-server {} listening on {}:{}, data in {}", GRANULAR_VERSION, host, port,
               data.string());
  if (!a.port_file.empty()) {
    const fs::path tmp = a.port_file + ".tmp";
    std::ofstream(tmp) << port << "\n";
    fs::rename(tmp, a.port_file);
  }

  // Leases of dead workers expire here, even when no worker is claiming.
  std::thread sweeper([&] {
    while (!g_stop) {
      std::this_thread::sleep_for(250ms);
      try {
        if (int n = store.expire_leases(server::now_ms()); n > 0) {
          spdlog::warn("{} lease(s) expired: their runs are requeued or failed", n);
          board.touch();
        }
      } catch (const std::exception& e) {
        spdlog::error("lease sweep failed: {}", e.what());
      }
    }
  });
  // Health says NOT_SERVING while a write has held the store for longer than --stuck-seconds
  // (a huge submit, a disk that stalls, another process holding the file's lock): reads still
  // answer, but new studies, claims and reports wait. It reads the store without locking it.
  std::thread watchdog([&] {
    const auto stuck_ms = static_cast<std::int64_t>(a.stuck_seconds * 1000);
    bool serving = true;
    while (!g_stop) {
      std::this_thread::sleep_for(100ms);
      const std::int64_t held = store.write_held_ms();
      const bool ok = held < stuck_ms;
      if (ok == serving) continue;
      serving = ok;
      server->GetHealthCheckService()->SetServingStatus(ok);
      if (ok)
        spdlog::info("health: SERVING (the store is writable again)");
      else
        spdlog::warn("health: NOT_SERVING (one write has held the store for {:.1f} s)",
                     double(held) / 1000.0);
    }
  });
  while (!g_stop)
    std::this_thread::sleep_for(100ms);
  spdlog::info("shutting down");
  server->Shutdown(std::chrono::system_clock::now() + 2s);
  sweeper.join();
  watchdog.join();
  metrics.reset();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // The child that verifies an uploaded archive (server/archive_verifier.hpp), started by the
  // server itself: `granular-server --verify-archive FILE SECONDS`.
  if (argc == 4 && std::string(argv[1]) == "--verify-archive")
    return server::verify_archive_main(argv[2], std::chrono::seconds(std::atoi(argv[3])));
  spdlog::set_default_logger(spdlog::stderr_color_mt("granular-server"));
  spdlog::cfg::load_env_levels();
  CLI::App app{"granular-server: the study service"};
  Args a;
  app.add_option("--listen", a.listen, "Address to listen on (port 0: any free port)")
      ->capture_default_str();
  app.add_option("--data", a.data, "Folder of the SQLite store and the run archives")->required();
  app.add_option("--port-file", a.port_file, "Write the port listened on to this file");
  app.add_option("--lease-seconds", a.lease_seconds,
                 "A run whose worker is silent this long is requeued")
      ->check(CLI::Range(0.5, 86400.0))
      ->capture_default_str();
  app.add_option("--heartbeat-seconds", a.heartbeat_seconds, "How often workers report")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  app.add_option("--max-attempts", a.max_attempts, "Attempts of a run before it is failed")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  app.add_option("--stuck-seconds", a.stuck_seconds,
                 "Health says NOT_SERVING while one write holds the store longer than this")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  app.add_option("--metrics-listen", a.metrics_listen,
                 "Serve the metrics (Prometheus text) at http://HOST:PORT/metrics (port 0: any "
                 "free port); off unless given");
  app.add_option("--metrics-port-file", a.metrics_port_file, "Write the metrics port to this file");
  app.add_option("--tls-cert", a.tls_cert, "TLS certificate chain (PEM); with --tls-key")
      ->envname("GRANULAR_TLS_CERT");
  app.add_option("--tls-key", a.tls_key, "TLS private key (PEM)")->envname("GRANULAR_TLS_KEY");
  app.add_option("--tokens", a.tokens,
                 "Token file: lines \"ROLE TOKEN\", roles reader, submitter, worker; every call "
                 "then needs a token")
      ->envname("GRANULAR_TOKENS");
  app.add_flag("--insecure", a.insecure,
               "Listen beyond loopback without TLS or tokens (anyone reaching the port may "
               "submit, run and read everything)");
  CLI11_PARSE(app, argc, argv);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    return serve(a);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
