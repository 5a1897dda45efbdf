// What the integration tests share: real processes (granular-server, granular-worker serve, the
// granular CLI) spawned with their output in files of a per-test temporary folder, waited on
// with deadlines and killed with SIGKILL or SIGTERM; gRPC stubs to the server for direct
// checks; read-only looks into the server's SQLite file.
//
// The binaries come from the build as compile definitions: GRANULAR_SERVER_BIN,
// GRANULAR_WORKER_BIN, GRANULAR_CLIENT_BIN (tests/CMakeLists.txt).
//
// Children are spawned with fork + execv and die with the test process (PR_SET_PDEATHSIG), so
// a crashed or timed-out test leaves no server behind. The death signal follows the thread that
// forked: spawn from the test's main thread only.
#pragma once

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "granular/v1/service.grpc.pb.h"

namespace granular::integration {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

// ---- waiting --------------------------------------------------------------------------------

// Polls `condition` every `every` until it holds (true) or `timeout` passes (false).
bool eventually(const std::function<bool()>& condition, std::chrono::milliseconds timeout,
                std::chrono::milliseconds every = 50ms);

// ---- files ----------------------------------------------------------------------------------

std::string read_text(const fs::path& path);  // "" when missing
void write_text(const fs::path& path, const std::string& text);

// A fresh folder under $TMPDIR (else /tmp), removed at the end unless the test failed (it is
// then kept, and its path printed, for a look at the logs).
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// ---- processes ------------------------------------------------------------------------------

// One child process, its stdout and stderr in `log_dir`/`name`.out and .err (appended to, so a
// restarted process under the same name keeps one history).
class Process {
 public:
  Process(std::string name, std::vector<std::string> argv, const fs::path& log_dir);
  ~Process();  // SIGKILL and reap, when still running
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  const std::string& name() const { return name_; }
  pid_t pid() const { return pid_; }
  // Reaps the child when it has exited.
  bool running();
  void signal(int sig);
  // SIGKILL, and waits for the child to be reaped.
  void kill9();
  // Waits for the exit; the exit status (128 + signal when killed by one), nullopt on timeout.
  std::optional<int> wait_exit(std::chrono::milliseconds timeout);
  std::optional<int> exit_status() const { return status_; }
  fs::path stdout_path() const;
  fs::path stderr_path() const;
  // stdout then stderr, as written so far.
  std::string output() const;

 private:
  std::string name_;
  fs::path log_dir_;
  pid_t pid_ = -1;
  std::optional<int> status_;
};

// What a finished CLI call gave.
struct CliResult {
  int exit_code = -1;  // -1: it did not end within its timeout (it was killed)
  std::string out, err;
};

// ---- the service ----------------------------------------------------------------------------

struct ServerOptions {
  double lease_seconds = 30.0;
  double heartbeat_seconds = 1.0;
  int max_attempts = 3;
  std::vector<std::string> extra_args;  // more flags (--tokens, --tls-cert, ...)
};

// granular-server on 127.0.0.1, on a free port the first time (--listen 127.0.0.1:0 and
// --port-file), on the same port after a restart.
class Server {
 public:
  Server(fs::path dir, ServerOptions options);
  ~Server();

  // Starts it and waits (up to `timeout`) for its port file. Fails the test when it exits or
  // the file does not appear.
  void start(std::chrono::milliseconds timeout = 30s);
  void kill9();
  // SIGTERM; returns its exit status (nullopt when it did not stop within `timeout`).
  std::optional<int> terminate(std::chrono::milliseconds timeout = 10s);
  bool running() { return process_ && process_->running(); }

  int port() const { return port_; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  const fs::path& data() const { return data_; }
  fs::path db_path() const { return data_ / "granular.db"; }
  std::string log() const;  // every start's output so far

  std::shared_ptr<grpc::Channel> channel() const;  // a new channel
  std::unique_ptr<v1::StudyService::Stub> studies() const;
  std::unique_ptr<v1::WorkerService::Stub> workers() const;

 private:
  fs::path dir_, data_;
  ServerOptions options_;
  int port_ = 0;
  int starts_ = 0;
  std::unique_ptr<Process> process_;
};

// A deadline for one unary call from the tests.
std::unique_ptr<grpc::ClientContext> call_context(std::chrono::milliseconds timeout = 10s);

// ---- the store, read-only -------------------------------------------------------------------

// Rows of a query on the server's SQLite file (opened read-only for the call), every column as
// text ("" for NULL). Fails the test on an SQLite error.
std::vector<std::vector<std::string>> query_db(const fs::path& db, const std::string& sql);

// ---- google.rpc error details ---------------------------------------------------------------

// The fields of the BadRequest field violations a failed status carries.
std::vector<std::string> bad_request_fields(const grpc::Status& status);

// grpc.health.v1.Health/Check with the empty service name: the status the server answers
// (1 SERVING, 2 NOT_SERVING), or -1 when the call fails. The health protos are not in the tree,
// so the call goes through the generic stub with hand-encoded bytes: the request
// HealthCheckRequest{} is empty, the answer HealthCheckResponse{status} is field 1, a varint.
int health_status(const std::shared_ptr<grpc::Channel>& channel,
                  std::chrono::milliseconds timeout = 10s);

// ---- a fixture: one temp folder, one server, workers, the CLI -------------------------------

class ServiceTest : public ::testing::Test {
 protected:
  ServiceTest();
  ~ServiceTest() override;
  void TearDown() override;  // on failure: the tail of every process's log

  const fs::path& dir() const { return temp_.path(); }

  // The server under test (one per test), started.
  Server& start_server(ServerOptions options = {});
  Server& server() { return *server_; }

  // `granular-worker serve` with --id `id`, its own --work folder, and `extra` flags.
  Process& start_worker(const std::string& id, std::vector<std::string> extra = {});
  Process& worker(const std::string& id);  // the latest started under that id

  // Runs the CLI against the server (--server ADDRESS first) and waits for its end.
  CliResult cli(std::vector<std::string> args, std::chrono::milliseconds timeout = 60s);

  // A study file in the temp folder.
  fs::path write_study(const std::string& name, const std::string& json);

  // Through the stub. Fail the test on an error.
  v1::SubmitStudyResponse submit(const std::string& json, const std::string& request_id);
  v1::StudyRecord get_study(const std::string& id);
  v1::RunRecord get_run(const std::string& id);
  std::vector<v1::RunRecord> list_runs(const std::string& study_id);
  std::vector<v1::MetricRow> series(const std::string& run_id);
  v1::GetResultsResponse results(const std::string& study_id);

  // Polls GetStudy until the study has no queued or running run; the last record seen.
  // (Server restarts in between are fine: failed calls are retried until the deadline.)
  v1::StudyRecord wait_study_ended(const std::string& id, std::chrono::milliseconds timeout);

 private:
  TempDir temp_;
  std::unique_ptr<Server> server_;
  std::vector<std::unique_ptr<Process>> workers_;
  int cli_calls_ = 0;
};

// ---- studies --------------------------------------------------------------------------------

// A tiny study (2 runs of 60 grains, to strain 0.05); `name` and the S values vary.
std::string tiny_study(const std::string& name, const std::string& size_spans = "[0.0, 0.5]",
                       double target_strain = 0.05, double checkpoint_every = 0.02);

bool ended(const v1::StudyRecord& study);  // nothing queued or running

// How often `needle` occurs in `text`.
int count_of(const std::string& text, const std::string& needle);

}  // namespace granular::integration
