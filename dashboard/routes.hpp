// What the dashboard serves (docs/dashboard.md): the pages, their scripts and styles, and the
// JSON API the pages read, each route a thin mapping of one StudyReader read (or the metrics
// scrape) onto HTTP.
//
//   GET /                                   the studies page
//   GET /studies/ID, /runs/ID, /compare, /status
//                                           the other pages (the same page; its script reads
//                                           the path)
//   GET /static/NAME                        the page's files (assets.hpp)
//   GET /api/studies?filter=&page_size=&page_token=
//   GET /api/studies/ID                     {study, runs}
//   GET /api/studies/ID/results             {results, pending}
//   GET /api/studies/ID/events              text/event-stream of WatchStudy's events
//   GET /api/runs/ID                        the run record
//   GET /api/runs/ID/series                 {rows}
//   GET /api/runs/ID/frame?index=K|strain=X&bins=N
//   GET /api/runs/ID/picture?index=K|strain=X&colouring=C&forces=0|1    image/svg+xml
//   GET /api/status                         the server's metrics, parsed
//
// An error is JSON {error, code} with an HTTP status for the gRPC one: 400 INVALID_ARGUMENT,
// 404 NOT_FOUND, 409 FAILED_PRECONDITION, 503 UNAVAILABLE or DEADLINE_EXCEEDED (the server is
// not reachable), 502 otherwise (the server refused the dashboard, or failed); 500 for a fault
// of the dashboard itself, 503 RESOURCE_EXHAUSTED when too many event streams are open, 403
// for a request whose Host header names another site.
#pragma once

#include <httplib.h>

#include <grpcpp/support/status.h>

#include <atomic>
#include <chrono>
#include <string>

#include "dashboard/metrics_scrape.hpp"
#include "dashboard/study_reader.hpp"

namespace granular::dashboard {

struct RouteOptions {
  // How long an event stream may stay silent before a keep-alive comment is written (which
  // is also when a browser that went away is noticed).
  std::chrono::milliseconds keep_alive{10000};
  // Set when the program stops: open event streams end within a second, so the HTTP server's
  // threads can be joined.
  const std::atomic<bool>* stopping = nullptr;
  // Event streams open now, and the most served at once (each holds a thread of the HTTP
  // server while its study runs; beyond the limit the answer is 503 and the page polls).
  std::atomic<int>* open_streams = nullptr;
  int max_streams = 24;
  // Requests must name the dashboard in their Host header: a loopback name or `listen_host`
  // (lower case; an IPv6 one in brackets), any port. Off with --insecure.
  bool check_host = false;
  std::string listen_host;
};

// The HTTP status that stands for a failed read's gRPC code.
int http_status_for(grpc::StatusCode code);

// Adds every route to `http`. `reader` and `metrics` must outlive it.
void add_routes(httplib::Server& http, StudyReader& reader, const MetricsScrape& metrics,
                const RouteOptions& options = {});

}  // namespace granular::dashboard
