// The dashboard's HTTP side over a real StudyService in process: each API route answers what
// the gRPC read answers, errors carry the HTTP status of their gRPC code, the page and its
// files are served from the program with their security headers, and an event stream relays
// WatchStudy.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/in_process_server.hpp"
// The dashboard's routes bring cpp-httplib, whose <resolv.h> defines a macro (_res) that
// breaks Eigen's headers (through the server's) when they come second.
#include "dashboard/assets.hpp"
#include "dashboard/metrics_scrape.hpp"
#include "dashboard/proto_json.hpp"
#include "dashboard/routes.hpp"
#include "dashboard/study_reader.hpp"
#include "http/listener.hpp"

namespace granular::dashboard {
namespace {

using json = nlohmann::json;
using namespace std::chrono_literals;

constexpr const char* kStudy =
    R"({"name": "dash <b>&", "case": "B", "sizeSpans": [0.0, 0.5], "seeds": [1, 2],)"
    R"( "lambdaMin": 1, "lambdaMax": 2, "particles": 60, "targetStrain": 0.05})";

class DashboardApi : public ::testing::Test {
 protected:
  DashboardApi() : reader_(server_.address(), {}, 10s), metrics_(""), listener_(8) {
    options_.keep_alive = 300ms;
    options_.stopping = &stopping_;
    options_.open_streams = &open_streams_;
    options_.max_streams = 1;
    add_routes(listener_.server(), reader_, metrics_, options_);
    port_ = listener_.start("127.0.0.1:0", "dashboard");
  }

  httplib::Result get(const std::string& path) {
    httplib::Client http("127.0.0.1", port_);
    http.set_read_timeout(10, 0);
    return http.Get(path);
  }
  // GET `path` from a second dashboard, over `reader` and `metrics`.
  static httplib::Result get_from(StudyReader& reader, const MetricsScrape& metrics,
                                  const std::string& path) {
    http::Listener other(2);
    add_routes(other.server(), reader, metrics);
    httplib::Client http("127.0.0.1", other.start("127.0.0.1:0", "dashboard"));
    return http.Get(path);
  }
  json get_json(const std::string& path, int status = 200) {
    const auto res = get(path);
    EXPECT_TRUE(res) << path;
    if (!res) return {};
    EXPECT_EQ(res->status, status) << path << ": " << res->body;
    EXPECT_EQ(res->get_header_value("Content-Type"), "application/json; charset=utf-8") << path;
    return json::parse(res->body);
  }

  testing::InProcessServer server_;
  StudyReader reader_;
  MetricsScrape metrics_;
  std::atomic<bool> stopping_{false};
  std::atomic<int> open_streams_{0};
  RouteOptions options_;
  http::Listener listener_;
  int port_ = 0;
};

TEST_F(DashboardApi, TheApiAnswersWhatTheServiceAnswers) {
  const v1::SubmitStudyResponse submitted = server_.submit(kStudy, "dash-1");
  const std::string id = submitted.study().id();

  const json list = get_json("/api/studies");
  ASSERT_EQ(list["studies"].size(), 1u);
  EXPECT_EQ(list["studies"][0]["id"], id);
  EXPECT_EQ(list["studies"][0]["study"]["name"], "dash <b>&");
  EXPECT_EQ(list["studies"][0]["state"], "RUN_STATE_QUEUED");
  EXPECT_EQ(list["studies"][0]["counts"]["queued"], 4);
  EXPECT_EQ(list["next_page_token"], "");

  const json one = get_json("/api/studies/" + id);
  EXPECT_EQ(one["study"], to_json(submitted.study()));
  ASSERT_EQ(one["runs"].size(), 4u);
  for (int i = 0; i < 4; ++i)
    EXPECT_EQ(one["runs"][i], to_json(submitted.runs(i)));

  const json results = get_json("/api/studies/" + id + "/results");
  EXPECT_TRUE(results["results"].empty());
  EXPECT_EQ(results["pending"].size(), 4u);

  const std::string run_id = submitted.runs(0).id();
  EXPECT_EQ(get_json("/api/runs/" + run_id), to_json(submitted.runs(0)));
  EXPECT_TRUE(get_json("/api/runs/" + run_id + "/series")["rows"].empty());

  // Filters and page sizes go through to ListStudies.
  EXPECT_EQ(get_json("/api/studies?filter=state%3DSUCCEEDED")["studies"].size(), 0u);
  server_.submit(kStudy, "dash-2");
  const json page = get_json("/api/studies?page_size=1");
  EXPECT_EQ(page["studies"].size(), 1u);
  EXPECT_NE(page["next_page_token"], "");
  const json second =
      get_json("/api/studies?page_size=1&page_token=" + page["next_page_token"].get<std::string>());
  EXPECT_EQ(second["studies"].size(), 1u);
  EXPECT_NE(second["studies"][0]["id"], page["studies"][0]["id"]);
}

TEST_F(DashboardApi, ErrorsCarryTheStatusOfTheirCode) {
  const json missing = get_json("/api/studies/st-0123456789abcdef", 404);
  EXPECT_EQ(missing["code"], "NOT_FOUND");
  EXPECT_NE(missing["error"].get<std::string>().find("GetStudy"), std::string::npos);
  EXPECT_EQ(get_json("/api/runs/run-0123456789abcdef/frame", 404)["code"], "NOT_FOUND");
  // The server's own refusals come through (a filter it cannot read).
  EXPECT_EQ(get_json("/api/studies?filter=colour%3Dred", 400)["code"], "INVALID_ARGUMENT");
  // Parameters the dashboard reads itself are checked before any call, naming the value.
  const json bad_index = get_json("/api/runs/run-0123456789abcdef/frame?index=-1", 400);
  EXPECT_NE(bad_index["error"].get<std::string>().find("index \"-1\""), std::string::npos);
  EXPECT_EQ(get_json("/api/runs/run-0123456789abcdef/picture?strain=abc", 400)["code"],
            "INVALID_ARGUMENT");
  EXPECT_EQ(get_json("/api/runs/run-0123456789abcdef/frame?index=1&strain=2", 400)["code"],
            "INVALID_ARGUMENT");
  EXPECT_EQ(get_json("/api/studies?page_size=100000", 400)["code"], "INVALID_ARGUMENT");
  EXPECT_EQ(get_json("/no/such/page", 404)["code"], "NOT_FOUND");
  EXPECT_EQ(get_json("/static/nothing.js", 404)["code"], "NOT_FOUND");

  EXPECT_EQ(http_status_for(grpc::StatusCode::UNAVAILABLE), 503);
  EXPECT_EQ(http_status_for(grpc::StatusCode::PERMISSION_DENIED), 502);
  EXPECT_EQ(http_status_for(grpc::StatusCode::FAILED_PRECONDITION), 409);
}

TEST_F(DashboardApi, AServerThatIsDownIsA503NamingTheCall) {
  StudyReader nowhere("127.0.0.1:1", {}, 2s);
  const auto res = get_from(nowhere, metrics_, "/api/studies");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 503);
  EXPECT_EQ(json::parse(res->body)["code"], "UNAVAILABLE");
  EXPECT_NE(res->body.find("ListStudies"), std::string::npos);
}

TEST_F(DashboardApi, ThePagesAndTheirFilesComeFromTheProgram) {
  for (const char* path :
       {"/", "/studies/st-0123456789abcdef", "/runs/run-1", "/compare", "/status"}) {
    const auto res = get(path);
    ASSERT_TRUE(res) << path;
    EXPECT_EQ(res->status, 200) << path;
    EXPECT_EQ(res->get_header_value("Content-Type"), "text/html; charset=utf-8");
    EXPECT_NE(res->body.find("<script type=\"module\" src=\"/static/app.js\">"), std::string::npos);
    // Only the page's own scripts run: no inline script, nothing from elsewhere.
    EXPECT_NE(res->get_header_value("Content-Security-Policy").find("script-src 'self'"),
              std::string::npos);
    EXPECT_EQ(res->get_header_value("X-Content-Type-Options"), "nosniff");
  }
  for (const char* name : {"app.js", "util.js", "plot.js", "pages.js", "style.css"}) {
    const Asset* asset = find_asset(name);
    ASSERT_NE(asset, nullptr) << name;
    const auto res = get(std::string("/static/") + name);
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 200);
    EXPECT_EQ(res->body, asset->body) << name;
    EXPECT_EQ(res->get_header_value("Content-Type"), asset->content_type);
  }
  // Only the embedded files, and the page itself only under its page paths.
  for (const char* path : {"/static/index.html", "/static/..%2Fmain.cpp", "/static/.hidden",
                           "/static/../routes.cpp", "/static/"}) {
    const auto res = get(path);
    ASSERT_TRUE(res) << path;
    EXPECT_EQ(res->status, 404) << path;
  }
  // Every answer carries the security headers once, files, API answers and errors alike.
  for (const char* path :
       {"/static/app.js", "/api/studies", "/api/studies/st-0123456789abcdef", "/nothing"}) {
    const auto res = get(path);
    ASSERT_TRUE(res) << path;
    EXPECT_EQ(res->get_header_value_count("Content-Security-Policy"), 1u) << path;
    EXPECT_EQ(res->get_header_value("Content-Security-Policy").find("unsafe"), std::string::npos)
        << path;
    EXPECT_EQ(res->get_header_value_count("X-Frame-Options"), 1u) << path;
    EXPECT_EQ(res->get_header_value_count("Cache-Control"), 1u) << path;
  }
}

TEST_F(DashboardApi, TheEventStreamRelaysWatchStudy) {
  // (One stream at a time in this fixture: RouteOptions::max_streams is 1.)
  const std::string id = server_.submit(kStudy, "dash-ev").study().id();
  httplib::Client http("127.0.0.1", port_);
  http.set_read_timeout(10, 0);
  std::string received;
  // Reads until the first progress event and a keep-alive comment have come, then leaves.
  const auto res =
      http.Get("/api/studies/" + id + "/events", [&](const char* data, std::size_t size) {
        received.append(data, size);
        return received.find(": waiting") == std::string::npos ||
               received.find("event: progress") == std::string::npos;
      });
  ASSERT_NE(received.find("event: progress\ndata: "), std::string::npos) << received;
  const std::size_t start = received.find("data: ") + 6;
  const json event = json::parse(received.substr(start, received.find('\n', start) - start));
  EXPECT_EQ(event["study"]["id"], id);
  EXPECT_EQ(event["runs"].size(), 4u);
  EXPECT_EQ(event["runs"][0]["phase"], "queued");
  EXPECT_NE(received.find(": waiting\n\n"), std::string::npos);

  // An unknown study is a 404, not a stream.
  EXPECT_EQ(get_json("/api/studies/st-0123456789abcdef/events", 404)["code"], "NOT_FOUND");
}

// Reads an event stream until `until` holds of what came, or the server ends it.
std::string read_events(int port, const std::string& path,
                        const std::function<bool(const std::string&)>& until,
                        std::string* cache_control = nullptr) {
  httplib::Client http("127.0.0.1", port);
  http.set_read_timeout(20, 0);
  std::string received;
  const auto res = http.Get(path, [&](const char* data, std::size_t size) {
    received.append(data, size);
    return !until(received);
  });
  if (res && cache_control) *cache_control = res->get_header_value("Cache-Control");
  return received;
}

TEST_F(DashboardApi, TheStreamEndsWithTheStudyAndWhenTheProgramStops) {
  const v1::SubmitStudyResponse submitted = server_.submit(kStudy, "dash-end");
  const std::string id = submitted.study().id();
  std::thread cancel([&] {
    std::this_thread::sleep_for(500ms);
    v1::CancelStudyRequest request;
    request.set_id(id);
    v1::StudyRecord record;
    grpc::ClientContext context;
    EXPECT_TRUE(server_.study_stub().CancelStudy(&context, request, &record).ok());
  });
  // The study's last event, then a clean end.
  std::string cache_control;
  const std::string text = read_events(
      port_, "/api/studies/" + id + "/events", [](const std::string&) { return false; },
      &cache_control);
  cancel.join();
  EXPECT_NE(text.find("\"final\":true"), std::string::npos) << text;
  EXPECT_NE(text.find("event: end\ndata: {}\n\n"), std::string::npos) << text;
  EXPECT_EQ(cache_control, "no-cache");
  // The stream is let go once its answer is written, just after the client has read its end.
  for (int i = 0; i < 250 && open_streams_.load() > 0; ++i)
    std::this_thread::sleep_for(20ms);
  EXPECT_EQ(open_streams_.load(), 0);

  // A running study's stream ends within about a second of the program stopping.
  const std::string running = server_.submit(kStudy, "dash-stop").study().id();
  std::thread stop([&] {
    std::this_thread::sleep_for(500ms);
    stopping_ = true;
  });
  const auto start = std::chrono::steady_clock::now();
  const std::string cut = read_events(port_, "/api/studies/" + running + "/events",
                                      [](const std::string&) { return false; });
  stop.join();
  // Not a timing claim: without the stop the stream of a queued study would stay open until the
  // client's 20 s read timeout, so ending well before it shows the stop was seen.
  EXPECT_LT(std::chrono::steady_clock::now() - start, 10s);
  EXPECT_NE(cut.find("event: progress"), std::string::npos);
  EXPECT_EQ(cut.find("event: end"), std::string::npos);
  for (int i = 0; i < 250 && open_streams_.load() > 0; ++i)
    std::this_thread::sleep_for(20ms);
  EXPECT_EQ(open_streams_.load(), 0);
}

TEST_F(DashboardApi, StreamsBeyondTheLimitAreRefusedAndALeavingBrowserFreesItsStream) {
  const std::string id = server_.submit(kStudy, "dash-limit").study().id();
  const std::string path = "/api/studies/" + id + "/events";
  std::atomic<bool> leave{false};
  std::thread first(
      [&] { read_events(port_, path, [&](const std::string&) { return leave.load(); }); });
  for (int i = 0; i < 250 && open_streams_.load() < 1; ++i)
    std::this_thread::sleep_for(20ms);
  ASSERT_EQ(open_streams_.load(), 1);
  // The limit is 1 here: a second stream is refused, saying why.
  const json refused = get_json(path, 503);
  EXPECT_EQ(refused["code"], "RESOURCE_EXHAUSTED");
  EXPECT_EQ(open_streams_.load(), 1);
  // The first browser leaves: its stream is freed at the next write (a keep-alive at most).
  leave = true;
  first.join();
  for (int i = 0; i < 250 && open_streams_.load() > 0; ++i)
    std::this_thread::sleep_for(20ms);
  EXPECT_EQ(open_streams_.load(), 0);
}

TEST_F(DashboardApi, ARequestNamingAnotherHostIsRefused) {
  http::Listener other(2);
  RouteOptions checked;
  checked.check_host = true;
  checked.listen_host = "127.0.0.1";
  add_routes(other.server(), reader_, metrics_, checked);
  const int port = other.start("127.0.0.1:0", "dashboard");
  httplib::Client http("127.0.0.1", port);
  std::string p = ":";
  p += std::to_string(port);
  // A page of another site whose name resolves to 127.0.0.1 sends its own name.
  const auto rebound = http.Get("/api/studies", {{"Host", "evil.example" + p}});
  ASSERT_TRUE(rebound);
  EXPECT_EQ(rebound->status, 403);
  EXPECT_NE(rebound->body.find("evil.example"), std::string::npos);
  EXPECT_EQ(rebound->get_header_value_count("Content-Security-Policy"), 1u);
  // Loopback names pass with any port or none: a tunnel (ssh -L 9000:127.0.0.1:PORT) sends
  // its own port, a browser leaves out port 80.
  for (const std::string& host : std::vector<std::string>{
           "127.0.0.1" + p, "localhost" + p, "LocalHost:9000", "127.0.0.1", "[::1]:9000"}) {
    const auto ok = http.Get("/api/studies", {{"Host", host}});
    ASSERT_TRUE(ok);
    EXPECT_EQ(ok->status, 200) << host;
  }
  for (const std::string& host :
       std::vector<std::string>{"127.0.0.1.evil.example" + p, "localhost.evil:80", "[::2]:80"}) {
    const auto refused = http.Get("/api/studies", {{"Host", host}});
    ASSERT_TRUE(refused);
    EXPECT_EQ(refused->status, 403) << host;
  }
}

TEST_F(DashboardApi, TheStatusSaysWhenNoMetricsAreConfiguredAndWhenTheyCannotBeRead) {
  const json none = get_json("/api/status");
  EXPECT_EQ(none["server"], server_.address());
  EXPECT_TRUE(none["metrics"].is_null());

  MetricsScrape nowhere("127.0.0.1:1");
  const auto res = get_from(reader_, nowhere, "/api/status");
  ASSERT_TRUE(res);
  const json status = json::parse(res->body);
  EXPECT_NE(status["metrics_error"].get<std::string>().find("127.0.0.1:1"), std::string::npos);
}

TEST(HostPort, ReadsTheAddressAndNamesWhatIsWrong) {
  EXPECT_EQ(http::parse_host_port("127.0.0.1:8080", "dashboard").port, 8080);
  EXPECT_EQ(http::parse_host_port("[::1]:0", "dashboard").host, "::1");
  for (const char* bad : {"localhost", "h:", "h:12abc", "h:70000", "h:-1"}) {
    try {
      http::parse_host_port(bad, "dashboard");
      ADD_FAILURE() << bad << " was accepted";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("dashboard"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace granular::dashboard
