#include "dashboard/routes.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "access/status_names.hpp"
#include "dashboard/assets.hpp"
#include "dashboard/watch_relay.hpp"

namespace granular::dashboard {

namespace {

using json = nlohmann::json;

// A query parameter that is not what it should be: HTTP 400, naming it.
class BadParameter : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Every answer (httplib's own error answers too) may not be framed or sniffed, nor kept in a
// cache; the page runs only its own scripts and styles (no inline script or style, nothing
// from elsewhere). Set once, after routing, so a header is never sent twice.
void secure(httplib::Response& res) {
  const auto set = [&res](const char* name, const char* value) {
    res.headers.erase(name);
    res.set_header(name, value);
  };
  set("X-Content-Type-Options", "nosniff");
  set("X-Frame-Options", "DENY");
  set("Content-Security-Policy",
      "default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data: blob:; "
      "connect-src 'self'; frame-ancestors 'none'");
  if (!res.has_header("Cache-Control")) res.set_header("Cache-Control", "no-store");
}

void send_json(httplib::Response& res, const json& body, int status = 200) {
  res.status = status;
  res.set_content(body.dump(-1, ' ', false, json::error_handler_t::replace),
                  "application/json; charset=utf-8");
}

void send_error(httplib::Response& res, int status, const std::string& code,
                const std::string& message) {
  send_json(res, {{"error", message}, {"code", code}}, status);
}

// Runs `body`, turning its exceptions into error answers.
void answer(httplib::Response& res, const std::function<void()>& body) {
  try {
    body();
  } catch (const ReadError& e) {
    send_error(res, http_status_for(e.code()), std::string(access::status_code_name(e.code())),
               e.what());
  } catch (const BadParameter& e) {
    send_error(res, 400, "INVALID_ARGUMENT", e.what());
  } catch (const std::exception& e) {
    // The dashboard's own fault (a reply it could not turn into JSON, say).
    spdlog::error("dashboard: {}", e.what());
    send_error(res, 500, "INTERNAL", e.what());
  }
}

int int_parameter(const httplib::Request& req, const char* name, int fallback, int low, int high) {
  if (!req.has_param(name)) return fallback;
  const std::string text = req.get_param_value(name);
  int value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || value < low ||
      value > high)
    throw BadParameter(std::string(name) + " \"" + text + "\" is not an integer in " +
                       std::to_string(low) + ".." + std::to_string(high));
  return value;
}

double double_parameter(const httplib::Request& req, const char* name) {
  const std::string text = req.get_param_value(name);
  std::size_t used = 0;
  double value = 0.0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (text.empty() || used != text.size() || !std::isfinite(value))
    throw BadParameter(std::string(name) + " \"" + text + "\" is not a number");
  return value;
}

// ?index=K or ?strain=X (not both); the last frame when neither.
FrameChoice frame_parameter(const httplib::Request& req) {
  FrameChoice frame;
  if (req.has_param("index") && req.has_param("strain"))
    throw BadParameter("give index or strain, not both");
  if (req.has_param("index")) {
    frame.kind = FrameChoice::Kind::Index;
    frame.index = int_parameter(req, "index", 0, 0, 1 << 30);
  } else if (req.has_param("strain")) {
    frame.kind = FrameChoice::Kind::Strain;
    frame.strain = double_parameter(req, "strain");
  }
  return frame;
}

void serve_page(httplib::Response& res) {
  const Asset* page = find_asset("index.html");
  res.set_content(std::string(page->body), std::string(page->content_type));
}

// One WatchStudy relayed as server-sent events: "event: progress" with the StudyEvent as
// data, ":" comments while nothing happens, "event: end" when the stream ends (with
// {error, code} when it failed).
void serve_events(httplib::Response& res, StudyReader& reader, const std::string& id,
                  const RouteOptions& options) {
  res.set_header("Cache-Control", "no-cache");
  auto relay = std::make_shared<WatchRelay>(reader, id);
  res.set_chunked_content_provider(
      "text/event-stream",
      [relay, options](std::size_t, httplib::DataSink& sink) {
        using namespace std::chrono_literals;
        const auto stopping = [&] {
          return options.stopping != nullptr && options.stopping->load();
        };
        // Waits in steps of at most a second, so a stopping program is seen quickly.
        WatchRelay::Next next;
        for (auto waited = 0ms; waited < options.keep_alive && !stopping(); waited += 1000ms) {
          next = relay->next(std::min<std::chrono::milliseconds>(1000ms, options.keep_alive));
          if (next.kind != WatchRelay::Next::Kind::Idle) break;
        }
        if (stopping()) return false;
        std::string text;
        switch (next.kind) {
          case WatchRelay::Next::Kind::Event:
            text = "event: progress\ndata: " + next.json + "\n\n";
            break;
          case WatchRelay::Next::Kind::Idle:
            text = ": waiting\n\n";
            break;
          case WatchRelay::Next::Kind::End:
            text =
                "event: end\ndata: " + (next.json.empty() ? std::string("{}") : next.json) + "\n\n";
            break;
        }
        if (!sink.write(text.data(), text.size())) return false;  // the browser left
        if (next.kind == WatchRelay::Next::Kind::End) sink.done();
        return true;
      },
      [relay, open = options.open_streams](bool) mutable {
        relay.reset();
        if (open != nullptr) --*open;
      });
}

// A Host header the dashboard answers: a loopback name or its listen host, with any port or
// none (a tunnel or port map may reach it on another port; a browser leaves out port 80). A page
// of another site whose name was rebound to 127.0.0.1 (DNS rebinding) sends its own name, so
// the name alone decides.
bool known_host(const std::string& header, const RouteOptions& options) {
  std::string name = header;
  const std::size_t colon = name.rfind(':');
  if (colon != std::string::npos && name.find(']', colon) == std::string::npos)
    name.resize(colon);  // "host:port" or "[v6]:port"; a bare "[v6]" has no port
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (const std::string& known : {std::string("127.0.0.1"), std::string("localhost"),
                                   std::string("[::1]"), options.listen_host})
    if (!known.empty() && name == known) return true;
  return false;
}

}  // namespace

int http_status_for(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::OUT_OF_RANGE:
      return 400;
    case grpc::StatusCode::NOT_FOUND:
      return 404;
    case grpc::StatusCode::FAILED_PRECONDITION:
      return 409;
    case grpc::StatusCode::UNAVAILABLE:
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return 503;
    default:
      return 502;
  }
}

void add_routes(httplib::Server& http, StudyReader& reader, const MetricsScrape& metrics,
                const RouteOptions& options) {
  const auto page = [](const httplib::Request&, httplib::Response& res) { serve_page(res); };
  http.Get("/", page);
  http.Get("/compare", page);
  http.Get("/status", page);
  http.Get(R"(/studies/[^/]+)", page);
  http.Get(R"(/runs/[^/]+)", page);

  http.Get(R"(/static/([A-Za-z0-9_.-]+))", [](const httplib::Request& req, httplib::Response& res) {
    secure(res);
    const Asset* asset = find_asset(req.matches[1].str());
    if (asset == nullptr || asset->name == "index.html") {
      send_error(res, 404, "NOT_FOUND", "no file " + req.matches[1].str());
      return;
    }
    res.set_content(std::string(asset->body), std::string(asset->content_type));
  });

  http.Get("/api/studies", [&reader](const httplib::Request& req, httplib::Response& res) {
    answer(res, [&] {
      send_json(res, reader.studies(req.get_param_value("filter"),
                                    int_parameter(req, "page_size", 50, 1, 1000),
                                    req.get_param_value("page_token")));
    });
  });
  http.Get(R"(/api/studies/([^/]+))",
           [&reader](const httplib::Request& req, httplib::Response& res) {
             answer(res, [&] { send_json(res, reader.study(req.matches[1].str())); });
           });
  http.Get(R"(/api/studies/([^/]+)/results)",
           [&reader](const httplib::Request& req, httplib::Response& res) {
             answer(res, [&] { send_json(res, reader.results(req.matches[1].str())); });
           });
  http.Get(R"(/api/studies/([^/]+)/events)",
           [&reader, options](const httplib::Request& req, httplib::Response& res) {
             answer(res, [&] {
               // GetStudy first, so an unknown id is a 404 rather than an event stream that ends.
               reader.study_record(req.matches[1].str());
               // Each open stream holds one of the HTTP server's threads for as long as the study
               // runs: beyond the limit the page is told to read the study instead (it polls).
               if (options.open_streams != nullptr) {
                 if (++*options.open_streams > options.max_streams) {
                   --*options.open_streams;
                   send_error(res, 503, "RESOURCE_EXHAUSTED",
                              std::to_string(options.max_streams) +
                                  " event streams are open, the most this dashboard serves: read "
                                  "/api/studies/ID instead");
                   return;
                 }
               }
               try {
                 serve_events(res, reader, req.matches[1].str(), options);
               } catch (...) {
                 // No stream was set up, so its releaser will not give the slot back.
                 if (options.open_streams != nullptr) --*options.open_streams;
                 throw;
               }
             });
           });
  http.Get(R"(/api/runs/([^/]+))", [&reader](const httplib::Request& req, httplib::Response& res) {
    answer(res, [&] { send_json(res, reader.run(req.matches[1].str())); });
  });
  http.Get(R"(/api/runs/([^/]+)/series)",
           [&reader](const httplib::Request& req, httplib::Response& res) {
             answer(res, [&] { send_json(res, reader.series(req.matches[1].str())); });
           });
  http.Get(R"(/api/runs/([^/]+)/frame)",
           [&reader](const httplib::Request& req, httplib::Response& res) {
             answer(res, [&] {
               send_json(res, reader.frame(req.matches[1].str(), frame_parameter(req),
                                           int_parameter(req, "bins", 36, 4, 360)));
             });
           });
  http.Get(R"(/api/runs/([^/]+)/picture)",
           [&reader](const httplib::Request& req, httplib::Response& res) {
             answer(res, [&] {
               const std::string colouring =
                   req.has_param("colouring") ? req.get_param_value("colouring") : "activity";
               const bool forces = int_parameter(req, "forces", 1, 0, 1) == 1;
               StudyReader::Picture picture =
                   reader.picture(req.matches[1].str(), frame_parameter(req), colouring, !forces);
               res.set_header("X-Frame-Index", std::to_string(picture.frame_index));
               char strain[32];
               std::snprintf(strain, sizeof strain, "%.17g", picture.strain);
               res.set_header("X-Strain", strain);
               res.set_content(std::move(picture.svg), "image/svg+xml");
             });
           });
  http.Get("/api/status", [&metrics, &reader](const httplib::Request&, httplib::Response& res) {
    answer(res, [&] {
      json out = {{"server", reader.address()}, {"metrics", nullptr}};
      if (metrics.configured()) {
        try {
          out["metrics"] = metrics.scrape();
        } catch (const std::exception& e) {
          out["metrics_error"] = e.what();
        }
      }
      send_json(res, out);
    });
  });
  http.Get("/favicon.ico", [](const httplib::Request&, httplib::Response& res) {
    res.status = 204;  // none: browsers ask for it on every page
  });
  http.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;
    if (res.status == 404)
      send_error(res, 404, "NOT_FOUND", "no page " + req.path);
    else
      send_error(res, res.status, "HTTP_" + std::to_string(res.status),
                 "the request could not be served (HTTP " + std::to_string(res.status) + ")");
  });
  http.set_pre_routing_handler([options](const httplib::Request& req, httplib::Response& res) {
    if (!options.check_host || known_host(req.get_header_value("Host"), options))
      return httplib::Server::HandlerResponse::Unhandled;
    send_error(res, 403, "PERMISSION_DENIED",
               "host \"" + req.get_header_value("Host") +
                   "\" is not this dashboard's address (give --insecure to answer any)");
    return httplib::Server::HandlerResponse::Handled;
  });
  http.set_post_routing_handler(
      [](const httplib::Request&, httplib::Response& res) { secure(res); });
  http.set_keep_alive_timeout(2);
}

}  // namespace granular::dashboard
