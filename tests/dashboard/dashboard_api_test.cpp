// The dashboard's HTTP side over a real StudyService in process: each API route answers what
// the gRPC read answers, errors carry the HTTP status of their gRPC code, the page and its
// files are served from the program with their security headers, and an event stream relays
// WatchStudy.
#include <gtest/gtest.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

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
    add_routes(listener_.server(), reader_, metrics_, options_);
    port_ = listener_.start("127.0.0.1:0", "dashboard");
  }

  httplib::Result get(const std::string& path) {
    httplib::Client http("127.0.0.1", port_);
    http.set_read_timeout(10, 0);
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
  http::Listener other(2);
  add_routes(other.server(), nowhere, metrics_);
  const int port = other.start("127.0.0.1:0", "dashboard");
  httplib::Client http("127.0.0.1", port);
  const auto res = http.Get("/api/studies");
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
  EXPECT_EQ(find_asset("../CMakeLists.txt"), nullptr);
}

TEST_F(DashboardApi, TheEventStreamRelaysWatchStudy) {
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

TEST_F(DashboardApi, TheStatusSaysWhenNoMetricsAreConfiguredAndWhenTheyCannotBeRead) {
  const json none = get_json("/api/status");
  EXPECT_EQ(none["server"], server_.address());
  EXPECT_TRUE(none["metrics"].is_null());

  MetricsScrape nowhere("127.0.0.1:1");
  http::Listener other(2);
  add_routes(other.server(), reader_, nowhere);
  const int port = other.start("127.0.0.1:0", "dashboard");
  httplib::Client http("127.0.0.1", port);
  const auto res = http.Get("/api/status");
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
