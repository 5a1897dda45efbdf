#include "tests/support/headless_browser.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <fstream>
#include <stdexcept>
#include <thread>

namespace granular::testing {

namespace {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

std::vector<unsigned char> base64_decode(const std::string& text) {
  std::array<int, 256> value{};
  value.fill(-1);
  const std::string alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  for (std::size_t i = 0; i < alphabet.size(); ++i)
    value[static_cast<unsigned char>(alphabet[i])] = static_cast<int>(i);
  std::vector<unsigned char> out;
  unsigned bits = 0;
  int count = 0;
  for (const char c : text) {
    const int v = value[static_cast<unsigned char>(c)];
    if (v < 0) continue;  // padding, line breaks
    bits = (bits << 6) | static_cast<unsigned>(v);
    count += 6;
    if (count >= 8) {
      count -= 8;
      out.push_back(static_cast<unsigned char>((bits >> count) & 0xFF));
    }
  }
  return out;
}

}  // namespace

HeadlessBrowser::HeadlessBrowser(const std::string& chromium, const std::filesystem::path& profile,
                                 const std::filesystem::path& log) {
  // Everything the child needs is made before fork(): the test process runs gRPC threads, and
  // a child of a threaded process may only call async-signal-safe functions until execv.
  const std::string profile_arg = "--user-data-dir=" + profile.string();
  std::vector<std::string> args = {chromium,
                                   "--headless",
                                   "--no-sandbox",  // tests run as root in CI
                                   "--disable-gpu",
                                   "--disable-dev-shm-usage",
                                   "--disable-extensions",
                                   "--no-first-run",
                                   "--no-default-browser-check",
                                   "--hide-scrollbars",
                                   "--remote-debugging-pipe",
                                   profile_arg,
                                   "about:blank"};
  std::vector<char*> argv;
  for (std::string& a : args)
    argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string log_path = log.string();
  int to[2], from[2];
  if (pipe(to) != 0 || pipe(from) != 0) throw std::runtime_error("pipe failed");
  const pid_t parent = getpid();
  pid_ = fork();
  if (pid_ < 0) throw std::runtime_error("fork failed");
  if (pid_ == 0) {
    setpgid(0, 0);  // its own group: the browser's helper processes are killed with it
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);
    // The browser reads commands on fd 3 and writes answers on fd 4: the pipe ends are first
    // moved above 4 so placing them cannot close one another.
    const int in = fcntl(to[0], F_DUPFD, 10), out = fcntl(from[1], F_DUPFD, 10);
    dup2(in, 3);
    dup2(out, 4);
    const int log_fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (log_fd >= 0) {
      dup2(log_fd, 1);
      dup2(log_fd, 2);
    }
    for (int fd = 5; fd < 1024; ++fd)
      close(fd);
    execv(argv[0], argv.data());
    _exit(127);
  }
  close(to[0]);
  close(from[1]);
  to_browser_ = to[1];
  from_browser_ = from[0];
  signal(SIGPIPE, SIG_IGN);
  // The first answer proves the browser is up.
  call("Browser.getVersion", json::object(), "", std::chrono::seconds(60));
}

HeadlessBrowser::~HeadlessBrowser() {
  if (pid_ > 0) {
    try {
      call("Browser.close", json::object(), "", std::chrono::seconds(5));
    } catch (const std::exception&) {
    }
    for (int i = 0; i < 50; ++i) {
      if (waitpid(pid_, nullptr, WNOHANG) == pid_) {
        pid_ = -1;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    if (pid_ > 0) {
      kill(-pid_, SIGKILL);
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  if (to_browser_ >= 0) close(to_browser_);
  if (from_browser_ >= 0) close(from_browser_);
}

void HeadlessBrowser::note_event(const json& message) {
  const std::string method = message.value("method", "");
  const json& params = message.contains("params") ? message["params"] : json::object();
  if (method == "Runtime.exceptionThrown") {
    const json& d = params["exceptionDetails"];
    std::string text = d.value("text", "exception");
    if (d.contains("exception") && d["exception"].contains("description"))
      text += ": " + d["exception"]["description"].get<std::string>();
    page_errors_.push_back(text);
  } else if (method == "Log.entryAdded" && params["entry"].value("level", "") == "error") {
    // Failed loads and Content-Security-Policy refusals come only this way.
    const json& entry = params["entry"];
    page_errors_.push_back("log: " + entry.value("text", "") + " " + entry.value("url", ""));
  } else if (method == "Runtime.consoleAPICalled" && params.value("type", "") == "error") {
    std::string text = "console.error:";
    for (const json& a : params["args"]) {
      text += ' ';
      text += a.contains("value") ? a["value"].dump() : a.value("description", "?");
    }
    page_errors_.push_back(text);
  }
}

json HeadlessBrowser::call(const std::string& method, const json& params,
                           const std::string& session, std::chrono::milliseconds timeout) {
  const int id = next_id_++;
  json message = {{"id", id}, {"method", method}, {"params", params}};
  if (!session.empty()) message["sessionId"] = session;
  std::string text = message.dump();
  text.push_back('\0');
  for (std::size_t sent = 0; sent < text.size();) {
    const ssize_t n = write(to_browser_, text.data() + sent, text.size() - sent);
    if (n <= 0) throw std::runtime_error("the browser went away (writing " + method + ")");
    sent += static_cast<std::size_t>(n);
  }
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    for (std::size_t end = pending_.find('\0'); end != std::string::npos;
         end = pending_.find('\0')) {
      const json reply = json::parse(pending_.substr(0, end));
      pending_.erase(0, end + 1);
      if (!reply.contains("id")) {
        note_event(reply);
        continue;
      }
      if (reply["id"] != id) continue;
      if (reply.contains("error")) throw std::runtime_error(method + ": " + reply["error"].dump());
      return reply.value("result", json::object());
    }
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    if (left <= 0) throw std::runtime_error(method + ": no answer from the browser in time");
    pollfd p{from_browser_, POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(left)) <= 0) continue;
    char buffer[65536];
    const ssize_t n = read(from_browser_, buffer, sizeof buffer);
    if (n <= 0) throw std::runtime_error("the browser went away (waiting for " + method + ")");
    pending_.append(buffer, static_cast<std::size_t>(n));
  }
}

std::string HeadlessBrowser::open(const std::string& url, int width, int height) {
  const json target = call("Target.createTarget", {{"url", "about:blank"}});
  const json attached =
      call("Target.attachToTarget", {{"targetId", target["targetId"]}, {"flatten", true}});
  const std::string session = attached["sessionId"];
  call("Runtime.enable", json::object(), session);
  call("Log.enable", json::object(), session);
  call("Page.enable", json::object(), session);
  call("Emulation.setDeviceMetricsOverride",
       {{"width", width}, {"height", height}, {"deviceScaleFactor", 1}, {"mobile", false}},
       session);
  navigate(session, url);
  return session;
}

void HeadlessBrowser::navigate(const std::string& session, const std::string& url) {
  const json result = call("Page.navigate", {{"url", url}}, session);
  if (result.contains("errorText") && !result["errorText"].get<std::string>().empty())
    throw std::runtime_error("cannot open " + url + ": " + result["errorText"].dump());
}

json HeadlessBrowser::eval(const std::string& session, const std::string& expression) {
  const json result =
      call("Runtime.evaluate",
           {{"expression", expression}, {"returnByValue", true}, {"awaitPromise", true}}, session);
  if (result.contains("exceptionDetails")) {
    const json& d = result["exceptionDetails"];
    std::string text = d.value("text", "exception");
    if (d.contains("exception") && d["exception"].contains("description"))
      text += ": " + d["exception"]["description"].get<std::string>();
    throw std::runtime_error("evaluating " + expression + ": " + text);
  }
  return result["result"].value("value", json());
}

bool HeadlessBrowser::wait_for(const std::string& session, const std::string& expression,
                               std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    try {
      if (eval(session, "Boolean(" + expression + ")") == true) return true;
    } catch (const std::runtime_error& e) {
      // A page between two documents (navigating) has no context to evaluate in: try again.
      // A browser that went away will not come back.
      if (std::string(e.what()).find("went away") != std::string::npos) throw;
    }
    if (Clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
}

void HeadlessBrowser::screenshot(const std::string& session, const std::filesystem::path& png) {
  const json metrics = call("Page.getLayoutMetrics", json::object(), session);
  const json& size = metrics["cssContentSize"];
  const json shot = call(
      "Page.captureScreenshot",
      {{"format", "png"},
       {"captureBeyondViewport", true},
       {"clip",
        {{"x", 0}, {"y", 0}, {"width", size["width"]}, {"height", size["height"]}, {"scale", 1}}}},
      session, std::chrono::seconds(60));
  const std::vector<unsigned char> bytes = base64_decode(shot["data"].get<std::string>());
  std::ofstream out(png, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error("cannot write " + png.string());
}

}  // namespace granular::testing
