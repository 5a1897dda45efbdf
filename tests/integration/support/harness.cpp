#include "tests/integration/support/harness.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <grpcpp/generic/generic_stub.h>

#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"

namespace granular::integration {

namespace {

using Clock = std::chrono::steady_clock;

std::string tail_of(const std::string& text, std::size_t bytes) {
  return text.size() <= bytes ? text : "..." + text.substr(text.size() - bytes);
}

}  // namespace

bool eventually(const std::function<bool()>& condition, std::chrono::milliseconds timeout,
                std::chrono::milliseconds every) {
  const auto until = Clock::now() + timeout;
  for (;;) {
    if (condition()) return true;
    if (Clock::now() >= until) return false;
    std::this_thread::sleep_for(every);
  }
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "";
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.flush();
  if (!out) ADD_FAILURE() << "cannot write " << path;
}

// ---- TempDir --------------------------------------------------------------------------------

TempDir::TempDir() {
  const char* tmp = std::getenv("TMPDIR");
  std::string pattern = std::string(tmp && *tmp ? tmp : "/tmp") + "/granular-integ-XXXXXX";
  if (::mkdtemp(pattern.data()) == nullptr)
    throw std::runtime_error("mkdtemp failed: " + std::string(std::strerror(errno)));
  path_ = pattern;
}

TempDir::~TempDir() {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  if (info != nullptr && info->result() != nullptr && info->result()->Failed()) {
    std::fprintf(stderr, "[integration] kept %s for a look\n", path_.c_str());
    return;
  }
  std::error_code ignored;
  fs::remove_all(path_, ignored);
}

// ---- Process --------------------------------------------------------------------------------

Process::Process(std::string name, std::vector<std::string> argv, const fs::path& log_dir)
    : name_(std::move(name)), log_dir_(log_dir) {
  if (argv.empty()) throw std::invalid_argument("Process: no argv");
  // Everything the child needs, prepared before fork (after it only async-signal-safe calls).
  std::vector<char*> args;
  for (std::string& a : argv)
    args.push_back(a.data());
  args.push_back(nullptr);
  const std::string out = stdout_path().string(), err = stderr_path().string();
  const pid_t parent = ::getpid();
  pid_ = ::fork();
  if (pid_ < 0) throw std::runtime_error("fork failed: " + std::string(std::strerror(errno)));
  if (pid_ == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);  // the test died before the prctl
    const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    const int in = ::open("/dev/null", O_RDONLY);
    if (o < 0 || e < 0 || in < 0) ::_exit(126);
    ::dup2(in, 0);
    ::dup2(o, 1);
    ::dup2(e, 2);
    ::execv(args[0], args.data());
    ::_exit(125);
  }
}

Process::~Process() {
  if (running()) kill9();
}

bool Process::running() {
  if (status_ || pid_ <= 0) return false;
  int st = 0;
  const pid_t r = ::waitpid(pid_, &st, WNOHANG);
  if (r == 0) return true;
  if (r == pid_)
    status_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  else
    status_ = -1;  // not our child any more: nothing to wait for
  return false;
}

void Process::signal(int sig) {
  if (running()) ::kill(pid_, sig);
}

void Process::kill9() {
  signal(SIGKILL);
  if (!wait_exit(10s)) ADD_FAILURE() << name_ << " (pid " << pid_ << ") survived SIGKILL";
}

std::optional<int> Process::wait_exit(std::chrono::milliseconds timeout) {
  if (!eventually([&] { return !running(); }, timeout, 10ms)) return std::nullopt;
  return status_;
}

fs::path Process::stdout_path() const {
  return log_dir_ / (name_ + ".out");
}
fs::path Process::stderr_path() const {
  return log_dir_ / (name_ + ".err");
}
std::string Process::output() const {
  return read_text(stdout_path()) + read_text(stderr_path());
}

// ---- Server ---------------------------------------------------------------------------------

Server::Server(fs::path dir, ServerOptions options)
    : dir_(std::move(dir)), data_(dir_ / "data"), options_(options) {}

Server::~Server() = default;

void Server::start(std::chrono::milliseconds timeout) {
  ASSERT_FALSE(process_ && process_->running()) << "the server is running already";
  const fs::path port_file = dir_ / ("server-port-" + std::to_string(++starts_));
  std::vector<std::string> argv = {
      GRANULAR_SERVER_BIN,
      "--listen",
      "127.0.0.1:" + std::to_string(port_),  // 0 the first time: any free port
      "--port-file",
      port_file.string(),
      "--data",
      data_.string(),
      "--lease-seconds",
      std::to_string(options_.lease_seconds),
      "--heartbeat-seconds",
      std::to_string(options_.heartbeat_seconds),
      "--max-attempts",
      std::to_string(options_.max_attempts)};
  argv.insert(argv.end(), options_.extra_args.begin(), options_.extra_args.end());
  const auto deadline = Clock::now() + timeout;
  process_ = std::make_unique<Process>("server", argv, dir_);
  int port = 0;
  const auto started = [&] {
    if (!process_->running()) return true;
    std::istringstream in(read_text(port_file));
    return bool(in >> port) && port > 0;
  };
  bool up = eventually(started, timeout);
  // A restart asks for the old port, which the killed process's socket may still hold for a
  // moment on a loaded machine: the server then exits at once, and is started again until the
  // deadline.
  while (up && port_ != 0 && !process_->running() && Clock::now() < deadline) {
    std::this_thread::sleep_for(200ms);
    process_ = std::make_unique<Process>("server", argv, dir_);
    up = eventually(started,
                    std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()));
  }
  ASSERT_TRUE(up) << "no port file from the server within " << timeout.count() << " ms\n" << log();
  ASSERT_TRUE(process_->running())
      << "the server exited with status " << process_->exit_status().value_or(-1) << "\n"
      << log();
  if (port_ != 0) {
    ASSERT_EQ(port, port_) << "a restarted server must listen on its old port";
  }
  port_ = port;
}

void Server::kill9() {
  if (process_) process_->kill9();
}

std::optional<int> Server::terminate(std::chrono::milliseconds timeout) {
  if (!process_) return std::nullopt;
  process_->signal(SIGTERM);
  return process_->wait_exit(timeout);
}

std::string Server::log() const {
  return read_text(dir_ / "server.out") + read_text(dir_ / "server.err");
}

std::shared_ptr<grpc::Channel> Server::channel() const {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(16 << 20);
  args.SetMaxSendMessageSize(16 << 20);
  // A fresh channel per caller: the concurrency test wants independent connections.
  args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  return grpc::CreateCustomChannel(address(), grpc::InsecureChannelCredentials(), args);
}

std::unique_ptr<v1::StudyService::Stub> Server::studies() const {
  return v1::StudyService::NewStub(channel());
}

std::unique_ptr<v1::WorkerService::Stub> Server::workers() const {
  return v1::WorkerService::NewStub(channel());
}

std::unique_ptr<grpc::ClientContext> call_context(std::chrono::milliseconds timeout) {
  auto ctx = std::make_unique<grpc::ClientContext>();
  ctx->set_deadline(std::chrono::system_clock::now() + timeout);
  return ctx;
}

// ---- the store ------------------------------------------------------------------------------

std::vector<std::vector<std::string>> query_db(const fs::path& db, const std::string& sql) {
  std::vector<std::vector<std::string>> rows;
  sqlite3* handle = nullptr;
  int rc = sqlite3_open_v2(db.c_str(), &handle, SQLITE_OPEN_READONLY, nullptr);
  if (rc != SQLITE_OK) {
    ADD_FAILURE() << "cannot open " << db << ": " << sqlite3_errstr(rc);
    sqlite3_close(handle);
    return rows;
  }
  sqlite3_busy_timeout(handle, 5000);
  sqlite3_stmt* stmt = nullptr;
  rc = sqlite3_prepare_v2(handle, sql.c_str(), -1, &stmt, nullptr);
  if (rc == SQLITE_OK) {
    while ((rc = sqlite3_step(stmt)) == SQLITE_ROW) {
      std::vector<std::string> row;
      for (int c = 0; c < sqlite3_column_count(stmt); ++c) {
        const auto* text = sqlite3_column_text(stmt, c);
        row.emplace_back(text ? reinterpret_cast<const char*>(text) : "");
      }
      rows.push_back(std::move(row));
    }
  }
  if (rc != SQLITE_DONE) ADD_FAILURE() << "query " << sql << ": " << sqlite3_errmsg(handle);
  sqlite3_finalize(stmt);
  sqlite3_close(handle);
  return rows;
}

// ---- error details --------------------------------------------------------------------------

std::vector<std::string> bad_request_fields(const grpc::Status& status) {
  std::vector<std::string> fields;
  google::rpc::Status details;
  if (!details.ParseFromString(status.error_details())) return fields;
  for (const auto& any : details.details()) {
    google::rpc::BadRequest bad;
    if (any.Is<google::rpc::BadRequest>() && any.UnpackTo(&bad))
      for (const auto& v : bad.field_violations())
        fields.push_back(v.field());
  }
  return fields;
}

int health_status(const std::shared_ptr<grpc::Channel>& channel,
                  std::chrono::milliseconds timeout) {
  grpc::GenericStub generic(channel);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + timeout);
  grpc::Slice empty(std::string{});  // a buffer without a slice is no message at all
  grpc::ByteBuffer request(&empty, 1), response;
  std::mutex mutex;
  std::condition_variable done_cv;
  bool done = false;
  grpc::Status status;
  generic.UnaryCall(&ctx, "/grpc.health.v1.Health/Check", grpc::StubOptions(), &request, &response,
                    [&](grpc::Status s) {
                      std::lock_guard lock(mutex);
                      status = std::move(s);
                      done = true;
                      done_cv.notify_one();
                    });
  {
    std::unique_lock lock(mutex);
    done_cv.wait(lock, [&] { return done; });  // the deadline ends the call
  }
  if (!status.ok()) return -1;
  std::vector<grpc::Slice> slices;
  if (!response.Dump(&slices).ok()) return -1;
  std::string bytes;
  for (const grpc::Slice& s : slices)
    bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
  if (bytes.size() != 2 || bytes[0] != '\x08') return -1;
  return bytes[1];
}

// ---- ServiceTest ----------------------------------------------------------------------------

ServiceTest::ServiceTest() = default;
ServiceTest::~ServiceTest() = default;

void ServiceTest::TearDown() {
  if (!HasFailure()) return;
  if (server_) std::fprintf(stderr, "---- server log\n%s\n", tail_of(server_->log(), 6000).c_str());
  for (const auto& w : workers_)
    std::fprintf(stderr, "---- %s log\n%s\n", w->name().c_str(),
                 tail_of(w->output(), 4000).c_str());
}

Server& ServiceTest::start_server(ServerOptions options) {
  server_ = std::make_unique<Server>(dir(), options);
  server_->start();
  return *server_;
}

Process& ServiceTest::start_worker(const std::string& id, std::vector<std::string> extra) {
  std::vector<std::string> argv = {GRANULAR_WORKER_BIN,
                                   "serve",
                                   "--server",
                                   server_->address(),
                                   "--id",
                                   id,
                                   "--work",
                                   (dir() / ("work-" + id)).string(),
                                   "--poll-seconds",
                                   "0.1"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  workers_.push_back(std::make_unique<Process>(id, std::move(argv), dir()));
  return *workers_.back();
}

Process& ServiceTest::worker(const std::string& id) {
  // The latest of that name: a worker started again under its id replaces the killed one.
  for (auto it = workers_.rbegin(); it != workers_.rend(); ++it)
    if ((*it)->name() == id) return **it;
  throw std::invalid_argument("no worker " + id);
}

CliResult ServiceTest::cli(std::vector<std::string> args, std::chrono::milliseconds timeout) {
  const std::string name = "cli-" + std::to_string(++cli_calls_);
  std::vector<std::string> argv = {GRANULAR_CLIENT_BIN, "--server", server_->address()};
  argv.insert(argv.end(), args.begin(), args.end());
  Process p(name, std::move(argv), dir());
  CliResult r;
  if (const auto status = p.wait_exit(timeout)) {
    r.exit_code = *status;
  } else {
    p.kill9();
    ADD_FAILURE() << "granular " << testing::PrintToString(args) << " did not end within "
                  << timeout.count() << " ms";
  }
  r.out = read_text(p.stdout_path());
  r.err = read_text(p.stderr_path());
  return r;
}

fs::path ServiceTest::write_study(const std::string& name, const std::string& json) {
  const fs::path path = dir() / (name + ".json");
  write_text(path, json);
  return path;
}

v1::SubmitStudyResponse ServiceTest::submit(const std::string& json,
                                            const std::string& request_id) {
  v1::SubmitStudyRequest req;
  req.set_study_json(json);
  req.set_request_id(request_id);
  v1::SubmitStudyResponse resp;
  const grpc::Status s = server_->studies()->SubmitStudy(call_context().get(), req, &resp);
  EXPECT_TRUE(s.ok()) << "SubmitStudy: " << s.error_message();
  return resp;
}

v1::StudyRecord ServiceTest::get_study(const std::string& id) {
  v1::GetStudyRequest req;
  req.set_id(id);
  v1::StudyRecord resp;
  const grpc::Status s = server_->studies()->GetStudy(call_context().get(), req, &resp);
  EXPECT_TRUE(s.ok()) << "GetStudy " << id << ": " << s.error_message();
  return resp;
}

v1::RunRecord ServiceTest::get_run(const std::string& id) {
  v1::GetRunRequest req;
  req.set_id(id);
  v1::RunRecord resp;
  const grpc::Status s = server_->studies()->GetRun(call_context().get(), req, &resp);
  EXPECT_TRUE(s.ok()) << "GetRun " << id << ": " << s.error_message();
  return resp;
}

std::vector<v1::RunRecord> ServiceTest::list_runs(const std::string& study_id) {
  std::vector<v1::RunRecord> runs;
  v1::ListRunsRequest req;
  req.set_study_id(study_id);
  req.set_page_size(1000);
  auto stub = server_->studies();
  for (;;) {
    v1::ListRunsResponse resp;
    const grpc::Status s = stub->ListRuns(call_context().get(), req, &resp);
    EXPECT_TRUE(s.ok()) << "ListRuns " << study_id << ": " << s.error_message();
    if (!s.ok()) return runs;
    runs.insert(runs.end(), resp.runs().begin(), resp.runs().end());
    if (resp.next_page_token().empty()) return runs;
    req.set_page_token(resp.next_page_token());
  }
}

std::vector<v1::MetricRow> ServiceTest::series(const std::string& run_id) {
  std::vector<v1::MetricRow> rows;
  v1::GetSeriesRequest req;
  req.set_run_id(run_id);
  req.set_page_size(100);  // several pages for a real run: the paging is part of the check
  auto stub = server_->studies();
  for (;;) {
    v1::GetSeriesResponse resp;
    const grpc::Status s = stub->GetSeries(call_context().get(), req, &resp);
    EXPECT_TRUE(s.ok()) << "GetSeries " << run_id << ": " << s.error_message();
    if (!s.ok()) return rows;
    rows.insert(rows.end(), resp.rows().begin(), resp.rows().end());
    if (resp.next_page_token().empty()) return rows;
    req.set_page_token(resp.next_page_token());
  }
}

v1::GetResultsResponse ServiceTest::results(const std::string& study_id) {
  v1::GetResultsRequest req;
  req.set_study_id(study_id);
  v1::GetResultsResponse resp;
  const grpc::Status s = server_->studies()->GetResults(call_context().get(), req, &resp);
  EXPECT_TRUE(s.ok()) << "GetResults " << study_id << ": " << s.error_message();
  return resp;
}

v1::StudyRecord ServiceTest::wait_study_ended(const std::string& id,
                                              std::chrono::milliseconds timeout) {
  v1::StudyRecord last;
  auto stub = server_->studies();
  const bool done = eventually(
      [&] {
        v1::GetStudyRequest req;
        req.set_id(id);
        v1::StudyRecord rec;
        if (!stub->GetStudy(call_context(2s).get(), req, &rec).ok()) return false;
        last = rec;
        return ended(rec);
      },
      timeout, 100ms);
  EXPECT_TRUE(done) << "study " << id << " did not end within " << timeout.count()
                    << " ms; last counts: " << last.counts().ShortDebugString();
  return last;
}

// ---- studies --------------------------------------------------------------------------------

std::string tiny_study(const std::string& name, const std::string& size_spans, double target_strain,
                       double checkpoint_every) {
  return R"({"name": ")" + name + R"(", "case": "A", "sizeSpans": )" + size_spans +
         R"(, "lambdaMin": 1, "lambdaMax": 2, "particles": 60, "inertialNumber": 0.02,)" +
         R"( "targetStrain": )" + std::to_string(target_strain) +
         R"(, "output": {"outputEveryStrain": 0.005, "checkpointEveryStrain": )" +
         std::to_string(checkpoint_every) + "}}";
}

bool ended(const v1::StudyRecord& study) {
  const v1::RunCounts& c = study.counts();
  return c.queued() == 0 && c.running() == 0 && c.succeeded() + c.failed() + c.cancelled() > 0;
}

int count_of(const std::string& text, const std::string& needle) {
  int n = 0;
  for (std::size_t at = text.find(needle); at != std::string::npos;
       at = text.find(needle, at + needle.size()))
    ++n;
  return n;
}

}  // namespace granular::integration
