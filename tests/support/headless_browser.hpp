// A real browser for the dashboard's tests: Debian's chromium, headless, driven over the Chrome
// DevTools protocol on a pipe (--remote-debugging-pipe: JSON messages ending in a NUL byte on
// file descriptors 3 and 4), so no WebSocket client and no npm tooling are needed. A tab runs
// the page's own scripts; a test evaluates expressions in it (reading the DOM, moving a
// slider), waits for conditions, and takes screenshots.
//
// The browser dies with the test process (PR_SET_PDEATHSIG); its output is in a log file.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace granular::testing {

class HeadlessBrowser {
 public:
  // Starts `chromium` with a fresh profile in `profile` and its output in `log`. Throws
  // std::runtime_error when it cannot be started or does not answer.
  HeadlessBrowser(const std::string& chromium, const std::filesystem::path& profile,
                  const std::filesystem::path& log);
  ~HeadlessBrowser();
  HeadlessBrowser(const HeadlessBrowser&) = delete;
  HeadlessBrowser& operator=(const HeadlessBrowser&) = delete;

  // Opens a tab of `width` x `height` CSS pixels on `url` and returns its session.
  std::string open(const std::string& url, int width = 1400, int height = 1000);
  // Navigates the tab to `url`.
  void navigate(const std::string& session, const std::string& url);
  // The value of a JavaScript expression in the tab (awaited when it is a promise). Throws
  // std::runtime_error with the page's exception text when it throws.
  nlohmann::json eval(const std::string& session, const std::string& expression);
  // Evaluates `expression` until it is true or `timeout` passes; returns whether it became true.
  bool wait_for(const std::string& session, const std::string& expression,
                std::chrono::milliseconds timeout);
  // The whole page as PNG.
  void screenshot(const std::string& session, const std::filesystem::path& png);
  // Uncaught exceptions, console errors and error log entries (failed loads, refusals of the
  // Content-Security-Policy) of the tabs so far, as read with the answers to calls.
  const std::vector<std::string>& page_errors() const { return page_errors_; }
  // Reads what the browser reported since the last call (one round trip).
  void flush_events() { call("Browser.getVersion", nlohmann::json::object()); }

 private:
  nlohmann::json call(const std::string& method, const nlohmann::json& params,
                      const std::string& session = "",
                      std::chrono::milliseconds timeout = std::chrono::seconds(30));
  void note_event(const nlohmann::json& message);

  pid_t pid_ = -1;
  int to_browser_ = -1, from_browser_ = -1;
  int next_id_ = 1;
  std::string pending_;  // bytes read past the last whole message
  std::vector<std::string> page_errors_;
};

}  // namespace granular::testing
