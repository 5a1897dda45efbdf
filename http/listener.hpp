// An HTTP server bound to one "HOST:PORT" and served on its own thread: the routes are set on
// server() before start(), and the destructor stops it. cpp-httplib answers each connection on
// a thread of its pool, so a handler may block (a stream of server-sent events) without
// holding up the others.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <thread>

// cpp-httplib stays out of this header: it includes <resolv.h>, whose macro `_res` breaks
// Eigen's headers in any file that includes both, Eigen second.
namespace httplib {
class Server;
}

namespace granular::http {

// The host and port of "HOST:PORT" ("[::1]:80" gives "::1"). Throws std::runtime_error naming
// `what` and the text when there is no port, or it is not a number in 0..65535.
struct HostPort {
  std::string host;
  int port = 0;
};
HostPort parse_host_port(const std::string& text, std::string_view what);

class Listener {
 public:
  // `threads`: connections served at once (each open event stream holds one).
  explicit Listener(int threads = 16);
  ~Listener();
  Listener(const Listener&) = delete;
  Listener& operator=(const Listener&) = delete;

  httplib::Server& server() { return *http_; }

  // Binds "HOST:PORT" (port 0: any free one), starts serving and returns the port; throws
  // std::runtime_error naming `what` and the address when it cannot be bound.
  int start(const std::string& listen, std::string_view what);
  // Stops serving and waits for the thread (also done by the destructor).
  void stop();

 private:
  std::unique_ptr<httplib::Server> http_;
  std::thread thread_;
};

}  // namespace granular::http
