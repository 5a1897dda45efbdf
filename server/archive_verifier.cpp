#include "server/archive_verifier.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

extern char** environ;

namespace granular::server {

namespace {

using archive::ArchiveError;
using archive::ArchiveSummary;
using nlohmann::json;

constexpr std::size_t kMaxReplyBytes = 1 << 20;  // a summary is a few kilobytes

json to_json(const ArchiveSummary& s) {
  return {{"params_hash", s.header.params_hash},
          {"params_text", s.header.params_text},
          {"run_name", s.header.run_name},
          {"particles", s.header.particles},
          {"complete", s.complete},
          {"frames", s.frames},
          {"grains", s.grains},
          {"rows", s.rows}};
}

ArchiveSummary from_json(const json& j) {
  ArchiveSummary s;
  s.header.params_hash = j.at("params_hash").get<std::string>();
  s.header.params_text = j.at("params_text").get<std::string>();
  s.header.run_name = j.at("run_name").get<std::string>();
  s.header.particles = j.at("particles").get<int>();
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
    throw std::runtime_error(std::string("archive check: pipe: ") + std::strerror(errno));
  Fd read_end{pipe_fds[0]}, write_end{pipe_fds[1]};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, write_end.fd, 1);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  const std::string limit = std::to_string(timeout.count());
  std::string prog = program.string(), flag = "--verify-archive", path = name, limit_flag = limit;
  char* argv[] = {prog.data(), flag.data(), path.data(), limit_flag.data(), nullptr};
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, prog.c_str(), &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0)
    throw std::runtime_error("archive check: cannot start " + prog + ": " + std::strerror(rc));
  ::close(write_end.fd);
  write_end.fd = -1;

  std::string reply;
  const auto deadline = std::chrono::steady_clock::now() + timeout + std::chrono::seconds(5);
  bool timed_out = false;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      timed_out = true;
      break;
    }
    pollfd p{read_end.fd, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(left.count()));
    if (ready < 0 && errno == EINTR) continue;
    if (ready <= 0) {
      timed_out = ready == 0;
      break;
    }
    char buf[4096];
    const ssize_t n = ::read(read_end.fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    if (reply.size() < kMaxReplyBytes) reply.append(buf, static_cast<std::size_t>(n));
  }
  if (timed_out) ::kill(pid, SIGKILL);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (timed_out) throw ArchiveError(name + ": the archive check took longer than " + limit + " s");
  if (WIFSIGNALED(status))
    throw ArchiveError(name + ": the archive check was killed by signal " +
                       std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) +
                       ") reading it: the file reaches a fault of the HDF5 library or a limit");
  json j;
  try {
    j = json::parse(reply);
  } catch (const json::exception&) {
    throw ArchiveError(name + ": the archive check ended with status " +
                       std::to_string(WEXITSTATUS(status)) + " and no summary");
  }
  if (WEXITSTATUS(status) != 0 || j.contains("error"))
    throw ArchiveError(j.value("error", name + ": refused by the archive check"));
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

ArchiveVerifier child_process_verifier(std::filesystem::path program,
                                       std::chrono::seconds timeout) {
  return [program = std::move(program), timeout](const std::filesystem::path& file) {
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
    std::cout << to_json(archive::verify(file)).dump() << std::endl;
    return 0;
  } catch (const std::exception& e) {
    std::cout << json{{"error", e.what()}}.dump() << std::endl;
    return 1;
  }
}

}  // namespace granular::server
