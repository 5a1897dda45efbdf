#include "server/archive_verifier.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <semaphore>
#include <string>

#include "server/rpc_status.hpp"

extern char** environ;

namespace granular::server {

namespace {

using archive::ArchiveError;
using archive::ArchiveSummary;
using nlohmann::json;

constexpr std::size_t kMaxReplyBytes = 16 << 20;  // a summary is the header: kilobytes

// The whole header, so that a summary from the child is the summary archive::verify returns
// (less the steady state): every field the server compares must cross.
json to_json(const ArchiveSummary& s) {
  const archive::ArchiveHeader& h = s.header;
  return {{"software_version", h.software_version},
          {"study_json", h.study_json},
          {"run_name", h.run_name},
          {"params_hash", h.params_hash},
          {"params_text", h.params_text},
          {"particles", h.particles},
          {"size_span", h.size_span},
          {"seed", h.seed},
          {"case", h.shape_case},
          {"complete", s.complete},
          {"frames", s.frames},
          {"grains", s.grains},
          {"rows", s.rows}};
}

ArchiveSummary from_json(const json& j) {
  ArchiveSummary s;
  archive::ArchiveHeader& h = s.header;
  h.software_version = j.at("software_version").get<std::string>();
  h.study_json = j.at("study_json").get<std::string>();
  h.run_name = j.at("run_name").get<std::string>();
  h.params_hash = j.at("params_hash").get<std::string>();
  h.params_text = j.at("params_text").get<std::string>();
  h.particles = j.at("particles").get<int>();
  h.size_span = j.at("size_span").get<double>();
  h.seed = j.at("seed").get<std::uint64_t>();
  h.shape_case = j.at("case").get<std::string>();
  s.complete = j.at("complete").get<bool>();
  s.frames = j.at("frames").get<std::size_t>();
  s.grains = j.at("grains").get<std::size_t>();
  s.rows = j.at("rows").get<std::size_t>();
  return s;
}

// Closes a descriptor on every path.
struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

ArchiveSummary run_child(const std::filesystem::path& program, const std::filesystem::path& file,
                         std::chrono::seconds timeout) {
  const std::string name = file.string();
  int pipe_fds[2];
  if (::pipe2(pipe_fds, O_CLOEXEC) != 0)
    throw Unavailable(std::string("archive check: pipe: ") + std::strerror(errno));
  Fd read_end{pipe_fds[0]}, write_end{pipe_fds[1]};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, write_end.fd, 1);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  const std::string limit = std::to_string(timeout.count());
  std::string prog = program.string(), flag = "--verify-archive", path = name, limit_arg = limit;
  char* argv[] = {prog.data(), flag.data(), path.data(), limit_arg.data(), nullptr};
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, prog.c_str(), &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw Unavailable("archive check: cannot start " + prog + ": " + std::strerror(rc));
  ::close(write_end.fd);
  write_end.fd = -1;

  // The child stops itself at `timeout` (alarm, CPU limit); the parent waits 5 s more, then
  // kills it. Anything but the end of its output kills it too, so the wait below is bounded.
  std::string reply;
  const auto deadline = std::chrono::steady_clock::now() + timeout + std::chrono::seconds(5);
  bool at_end = false;
  while (!at_end) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) break;
    pollfd p{read_end.fd, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(left.count()));
    if (ready < 0 && errno == EINTR) continue;
    if (ready <= 0) break;
    char buf[4096];
    const ssize_t n = ::read(read_end.fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) break;
    if (n == 0) at_end = true;
    if (reply.size() < kMaxReplyBytes)
      reply.append(buf, static_cast<std::size_t>(std::max<ssize_t>(n, 0)));
  }
  if (!at_end) ::kill(pid, SIGKILL);
  int status = 0;
  pid_t waited = -1;
  while ((waited = ::waitpid(pid, &status, 0)) < 0 && errno == EINTR) {
  }
  if (waited != pid)
    throw Unavailable("archive check of " + name + ": lost its process (" + std::strerror(errno) +
                      ")");
  if (!at_end ||
      (WIFSIGNALED(status) &&
       (WTERMSIG(status) == SIGALRM || WTERMSIG(status) == SIGXCPU || WTERMSIG(status) == SIGKILL)))
    throw Unavailable("archive check of " + name + ": took longer than " + limit +
                      " s; the upload may be sent again");
  if (WIFSIGNALED(status))
    throw ArchiveError(name + ": the archive check was killed by signal " +
                       std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) +
                       ") reading it: the file reaches a fault of the HDF5 library");
  json j;
  try {
    j = json::parse(reply);
  } catch (const json::exception&) {
    throw ArchiveError(name + ": the archive check ended with status " +
                       std::to_string(WEXITSTATUS(status)) + " and no summary");
  }
  if (WEXITSTATUS(status) != 0 || j.contains("error")) {
    const auto error = j.find("error");
    throw ArchiveError(error != j.end() && error->is_string()
                           ? error->get<std::string>()
                           : name + ": refused by the archive check");
  }
  try {
    return from_json(j);
  } catch (const json::exception& e) {
    throw ArchiveError(name + ": the archive check's summary is malformed: " + e.what());
  }
}

}  // namespace

ArchiveVerifier in_process_verifier() {
  return [](const std::filesystem::path& file) { return archive::verify(file); };
}

ArchiveVerifier child_process_verifier(std::filesystem::path program, std::chrono::seconds timeout,
                                       int concurrent, std::chrono::seconds slot_wait) {
  // Shared by every copy of the verifier: at most `concurrent` children at a time, each with
  // up to 2 GiB; a call that cannot start one in time is told to try again.
  auto slots = std::make_shared<std::counting_semaphore<>>(std::max(concurrent, 1));
  return
      [program = std::move(program), timeout, slots, slot_wait](const std::filesystem::path& file) {
        if (!slots->try_acquire_for(slot_wait))
          throw Unavailable("archive check of " + file.string() + ": every checker was busy for " +
                            std::to_string(slot_wait.count()) + " s; the upload may be sent again");
        struct Release {
          std::counting_semaphore<>& s;
          ~Release() { s.release(); }
        } release{*slots};
        return run_child(program, file, timeout);
      };
}

int verify_archive_main(const std::filesystem::path& file, std::chrono::seconds limit) {
  const rlim_t seconds = static_cast<rlim_t>(limit.count() > 0 ? limit.count() : 120);
  const rlimit cpu{seconds, seconds + 1};
  const rlimit memory{rlim_t(2) << 30, rlim_t(2) << 30};
  ::setrlimit(RLIMIT_CPU, &cpu);
  ::setrlimit(RLIMIT_AS, &memory);
  ::alarm(static_cast<unsigned>(seconds));  // wall time: a file may make the reader wait
  try {
    std::cout << to_json(archive::verify(file)).dump(-1, ' ', false, json::error_handler_t::replace)
              << std::endl;
    return 0;
  } catch (const std::exception& e) {
    // The message may quote bytes of the file: invalid UTF-8 is replaced, not thrown on.
    std::cout << json{{"error", e.what()}}.dump(-1, ' ', false, json::error_handler_t::replace)
              << std::endl;
    return 1;
  }
}

}  // namespace granular::server
