#include "worker/serve_command.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <mutex>
#include <random>
#include <thread>
#include <vector>

#include "worker/leased_run.hpp"
#include "worker/server_link.hpp"

namespace granular {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::atomic<bool> g_stop{false};

void on_signal(int) {
  g_stop = true;
}

struct ServeArgs {
  std::string server;
  int slots = 1;
  int threads = 1;
  std::string work;
  std::string id;
  double poll_seconds = 1.0;
  double exit_when_idle = 0.0;
  std::string token_file, tls_ca;
};

std::string host_name() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0) return "unknown-host";
  return buf;
}

std::string default_worker_id() {
  std::random_device rd;
  char suffix[9];
  std::snprintf(suffix, sizeof suffix, "%08x", rd());
  return host_name() + "-" + std::to_string(getpid()) + "-" + suffix;
}

// Sleeps up to `d`, waking early when asked to stop.
void nap(std::chrono::milliseconds d) {
  const auto until = Clock::now() + d;
  while (!g_stop && Clock::now() < until)
    std::this_thread::sleep_for(std::min<std::chrono::milliseconds>(
        std::chrono::milliseconds(100),
        std::chrono::duration_cast<std::chrono::milliseconds>(until - Clock::now())));
}

int serve(const ServeArgs& args) {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const std::string id = args.id.empty() ? default_worker_id() : args.id;
  const fs::path work = args.work.empty() ? fs::temp_directory_path() / ("granular-worker-" + id)
                                          : fs::path(args.work);

  // The address and the security files first: a worker refused for a bad one leaves no folder
  // behind.
  access::ClientSecurity security;
  std::string server;
  try {
    server = access::resolve_server(args.server, std::getenv(access::kServerEnv));
    security = access::client_security(args.token_file, args.tls_ca);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 2;
  }
  std::error_code made;
  fs::create_directories(work, made);
  if (made) {
    spdlog::error("cannot create the work folder {}: {}", work.string(), made.message());
    return 2;
  }
  ServerLink link(server, id, g_stop, security);
  v1::RegisterWorkerResponse reg;
  try {
    reg = link.register_worker(args.slots, host_name());
  } catch (const Stopping&) {
    return 130;
  } catch (const std::exception& e) {
    spdlog::error("cannot register with {}: {}", server, e.what());
    return 1;
  }
  LeasedRunOptions options;
  options.work_dir = work;
  options.threads = args.threads;
  options.heartbeat = std::chrono::milliseconds(
      std::max(200, reg.heartbeat_seconds() > 0 ? reg.heartbeat_seconds() * 1000 : 2000));
  spdlog::info(
      "worker {} serving {} with {} slot(s) of {} thread(s), lease {} s, heartbeat {} ms, files in "
      "{}",
      id, server, args.slots, args.threads, reg.lease_seconds(), options.heartbeat.count(),
      work.string());

  std::mutex idle_mutex;
  auto last_busy = Clock::now();
  std::atomic<int> busy{0};
  const auto poll = std::chrono::milliseconds(std::llround(args.poll_seconds * 1000));
  auto slot = [&](int k) {
    while (!g_stop) {
      std::optional<v1::RunAssignment> run;
      try {
        run = link.claim();
      } catch (const Stopping&) {
        return;
      } catch (const std::exception& e) {
        spdlog::warn("slot {}: claim failed: {}", k, e.what());
        nap(poll);
        continue;
      }
      if (!run) {
        if (args.exit_when_idle > 0.0 && busy == 0) {
          std::lock_guard lock(idle_mutex);
          if (std::chrono::duration<double>(Clock::now() - last_busy).count() >=
              args.exit_when_idle) {
            spdlog::info("slot {}: idle for {} s, leaving", k, args.exit_when_idle);
            return;
          }
        }
        nap(poll);
        continue;
      }
      ++busy;
      run_leased(link, *run, options, g_stop);
      --busy;
      std::lock_guard lock(idle_mutex);
      last_busy = Clock::now();
    }
  };
  std::vector<std::thread> threads;
  for (int k = 0; k < args.slots; ++k)
    threads.emplace_back(slot, k);
  for (std::thread& t : threads)
    t.join();
  spdlog::info("worker {} stopped", id);
  return g_stop ? 130 : 0;
}

}  // namespace

void register_serve_command(CLI::App& app) {
  auto args = std::make_shared<ServeArgs>();
  CLI::App* cmd = app.add_subcommand("serve", "Lease runs from a granular-server and run them");
  cmd->add_option("--server", args->server,
                  "Server address HOST:PORT (default: $GRANULAR_SERVER, else " +
                      std::string(access::kDefaultServer) + ")");
  cmd->add_option("--token-file", args->token_file,
                  "File holding this worker's token (env GRANULAR_TOKEN_FILE, or the token in "
                  "GRANULAR_TOKEN)");
  cmd->add_option("--tls-ca", args->tls_ca,
                  "CA certificate (PEM) to check the server's TLS certificate (env "
                  "GRANULAR_TLS_CA); without it the channel is plaintext");
  cmd->add_option("--slots", args->slots, "Runs at a time (each on --threads cores)")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  cmd->add_option("--threads", args->threads,
                  "Threads of the contact solver per run: slots x threads should not exceed the "
                  "cores (docs/performance.md, parallel solve)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  cmd->add_option("--work", args->work, "Folder for the runs' local files (default: a temp dir)");
  cmd->add_option("--id", args->id, "Worker id (default: host-pid-random)");
  cmd->add_option("--poll-seconds", args->poll_seconds, "Pause between claims when idle")
      ->check(CLI::Range(0.01, 3600.0))
      ->capture_default_str();
  cmd->add_option("--exit-when-idle", args->exit_when_idle,
                  "Leave after this many seconds with nothing queued (0: never)")
      ->check(CLI::NonNegativeNumber);
  cmd->callback([args] { std::exit(serve(*args)); });
}

}  // namespace granular
