// granular-dashboard in a real browser (Debian's chromium, headless; tests/support/
// headless_browser.hpp) over a real server and worker on 127.0.0.1: every page is opened and
// its scripts run; the plots hold the points the data has; live progress advances without a
// reload; the frame slider changes the frame shown; the JSON API answers what GetResults
// answers; the status page shows the server's metrics. Screenshots of each page are kept in
// the build folder (test-artifacts/dashboard/).
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "dashboard/proto_json.hpp"
#include "tests/integration/support/harness.hpp"
#include "tests/support/headless_browser.hpp"

// After the project's headers: see tests/dashboard/dashboard_api_test.cpp.
#include <httplib.h>

namespace granular::integration {
namespace {

using json = nlohmann::json;
using testing::HeadlessBrowser;

class DashboardBrowserTest : public ServiceTest {
 protected:
  void SetUp() override {
    if (std::string(GRANULAR_CHROMIUM).empty())
      GTEST_SKIP() << "chromium was not found when the build was configured; install it "
                      "(deploy/install-deps.sh) and configure again to run the browser tests";
    artifacts_ = fs::path(GRANULAR_TEST_ARTIFACTS) / "dashboard";
    fs::create_directories(artifacts_);
  }

  // Server with metrics, the dashboard reading it, a browser.
  void start_all() {
    const fs::path metrics_port = dir() / "metrics-port";
    ServerOptions options;
    options.extra_args = {"--metrics-listen", "127.0.0.1:0", "--metrics-port-file",
                          metrics_port.string()};
    ASSERT_NO_FATAL_FAILURE(start_server(options));
    ASSERT_TRUE(eventually([&] { return !read_text(metrics_port).empty(); }, 10s));
    const fs::path port_file = dir() / "dashboard-port";
    dashboard_ = std::make_unique<Process>(
        "dashboard",
        std::vector<std::string>{GRANULAR_DASHBOARD_BIN, "--server", server().address(), "--listen",
                                 "127.0.0.1:0", "--port-file", port_file.string(), "--metrics",
                                 "127.0.0.1:" + std::to_string(std::stoi(read_text(metrics_port)))},
        dir());
    ASSERT_TRUE(eventually([&] { return !read_text(port_file).empty(); }, 10s))
        << dashboard_->output();
    port_ = std::stoi(read_text(port_file));
    browser_ = std::make_unique<HeadlessBrowser>(GRANULAR_CHROMIUM, dir() / "chromium-profile",
                                                 dir() / "chromium.log");
  }

  std::string url(const std::string& path) const {
    return "http://127.0.0.1:" + std::to_string(port_) + path;
  }
  json api(const std::string& path) {
    httplib::Client http("127.0.0.1", port_);
    http.set_read_timeout(30, 0);
    const auto res = http.Get(path);
    if (!res || res->status != 200)
      throw std::runtime_error("GET " + path + " failed" + (res ? ": " + res->body : ""));
    return json::parse(res->body);
  }
  // Opens `path` and waits for its view to be drawn.
  std::string open(const std::string& path) {
    const std::string tab = browser_->open(url(path));
    EXPECT_TRUE(ready(tab)) << path << "\n" << dashboard_->output();
    return tab;
  }
  bool ready(const std::string& tab) {
    return browser_->wait_for(tab, "document.getElementById('page')?.dataset.state === 'ready'",
                              60s);
  }
  json eval(const std::string& tab, const std::string& js) { return browser_->eval(tab, js); }
  void shot(const std::string& tab, const std::string& name) {
    browser_->screenshot(tab, artifacts_ / (name + ".png"));
    EXPECT_GT(fs::file_size(artifacts_ / (name + ".png")), 10000u) << name;
  }
  // data-count of every series of the figure `name`, in order.
  std::vector<int> counts(const std::string& tab, const std::string& name) {
    return eval(tab, "[...document.querySelectorAll('[data-plot=\"" + name +
                         "\"] g.series')].map((g) => Number(g.dataset.count))")
        .get<std::vector<int>>();
  }
  void TearDown() override {
    if (browser_) {
      browser_->flush_events();
      for (const std::string& e : browser_->page_errors())
        ADD_FAILURE() << "page error: " << e;
    }
    browser_.reset();
    ServiceTest::TearDown();
  }

  fs::path artifacts_;
  std::unique_ptr<Process> dashboard_;
  std::unique_ptr<HeadlessBrowser> browser_;
  int port_ = 0;
};

TEST_F(DashboardBrowserTest, EveryPageShowsTheStudiesLiveAndMatchesTheService) {
  ASSERT_NO_FATAL_FAILURE(start_all());
  const std::string id =
      submit(tiny_study("browser-A", "[0.0, 0.5]", 0.05, 0.02), "b-1").study().id();

  // The studies page, open before any worker: it shows the study queued and updates itself.
  const std::string list = open("/");
  EXPECT_EQ(eval(list, "document.querySelector('#studies tbody tr').dataset.study"), id);
  EXPECT_EQ(eval(list, "document.getElementById('page').dataset.live"), "yes");
  eval(list, "window.sameDocument = 1");
  // The study page too, live through the event stream.
  const std::string study = open("/studies/" + id);
  EXPECT_EQ(eval(study, "document.getElementById('page').dataset.live"), "yes");
  EXPECT_EQ(eval(study, "document.querySelectorAll('#progress tbody tr').length"), 2);

  start_worker("w1");
  // Live progress: some strain shows in the study page's table without a reload.
  EXPECT_TRUE(browser_->wait_for(
      study,
      "[...document.querySelectorAll('#progress .bar')].some((b) => Number(b.dataset.fraction) "
      "> 0)",
      180s));
  // The first event came at once (the study queued); a strain above zero came with a later one.
  EXPECT_GE(
      std::stoi(eval(study, "document.getElementById('page').dataset.events").get<std::string>()),
      2);
  EXPECT_EQ(eval(study, "document.getElementById('page').dataset.live"), "yes");
  shot(study, "study-running");
  const v1::StudyRecord done = wait_study_ended(id, 240s);
  ASSERT_EQ(done.state(), v1::RUN_STATE_SUCCEEDED);

  // Both pages reach the end on their own.
  EXPECT_TRUE(browser_->wait_for(
      list, "document.querySelector('#studies tbody tr').dataset.state === 'SUCCEEDED'", 30s));
  EXPECT_EQ(eval(list, "window.sameDocument"), 1);  // no reload happened
  EXPECT_TRUE(browser_->wait_for(
      study, "document.querySelectorAll('#results tbody tr').length === 2", 30s));
  EXPECT_EQ(eval(study, "document.getElementById('study-state').textContent"), "SUCCEEDED");
  for (const char* plot : {"nu", "q_over_p", "Z", "c0"})
    EXPECT_EQ(counts(study, "study-" + id + "-" + plot), std::vector<int>{2}) << plot;
  shot(list, "studies");
  shot(study, "study");

  // The JSON API answers what GetResults answers (the details parsed from their JSON text).
  const v1::GetResultsResponse results = this->results(id);
  json expected = dashboard::to_json(results);
  const json answered = api("/api/studies/" + id + "/results");
  ASSERT_EQ(answered["results"].size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    json e = expected["results"][i], a = answered["results"][i];
    EXPECT_EQ(a["details"], json::parse(e["details_json"].get<std::string>()));
    e.erase("details_json");
    a.erase("details");
    EXPECT_EQ(a, e);
  }
  // The table shows the stored means.
  const double qp0 = results.results(0).q_over_p().mean();
  const std::string cell =
      eval(study, "document.querySelector('#results tbody tr').children[4].textContent");
  EXPECT_NEAR(std::stod(cell.substr(0, cell.find(' '))), qp0, 1e-3 * std::abs(qp0) + 1e-12) << cell;

  // A run: its series plots hold every row; the slider picks a frame, the picture follows.
  const std::string run_id = results.results(0).run_id();
  const std::size_t rows = series(run_id).size();
  ASSERT_GT(rows, 3u);
  const std::string run = open("/runs/" + run_id);
  EXPECT_TRUE(
      browser_->wait_for(run, "document.getElementById('frame')?.dataset.loading === 'no'", 60s));
  for (const char* key :
       {"q_over_p", "solid_fraction", "p", "coordination", "floating_fraction", "nlgs_iterations"})
    EXPECT_EQ(counts(run, results.results(0).name() + "-" + key),
              std::vector<int>{static_cast<int>(rows)})
        << key;
  EXPECT_EQ(eval(run, "document.querySelectorAll('rect.band').length"), 6);  // steady window
  const int frames =
      std::stoi(eval(run, "document.getElementById('frame-slider').max").get<std::string>()) + 1;
  ASSERT_GE(frames, 2);
  EXPECT_EQ(eval(run, "document.getElementById('frame').dataset.frame"),
            std::to_string(frames - 1));
  EXPECT_GT(eval(run, "document.querySelectorAll('#classes tbody tr').length").get<int>(), 0);
  EXPECT_EQ(eval(run,
                 "document.querySelectorAll('[data-plot$=\"-probability\"] circle.pt')"
                 ".length"),
            36);  // the default 36 angular bins
  shot(run, "run-last-frame");
  eval(run,
       "(() => { const s = document.getElementById('frame-slider'); s.value = 0; "
       "s.dispatchEvent(new Event('input')); })()");
  EXPECT_TRUE(
      browser_->wait_for(run, "document.getElementById('frame').dataset.frame === '0'", 30s));
  EXPECT_TRUE(browser_->wait_for(run,
                                 "document.getElementById('picture').complete && "
                                 "document.getElementById('picture').naturalWidth > 0 && "
                                 "document.getElementById('picture').src.includes('index=0')",
                                 30s));
  const double strain0 =
      std::stod(eval(run, "document.getElementById('frame').dataset.strain").get<std::string>());
  const json first = api("/api/runs/" + run_id + "/frame?index=0");
  EXPECT_DOUBLE_EQ(strain0, first["strain"].get<double>());
  shot(run, "run-first-frame");
  // The frame is in the address: a reload shows the same one.
  EXPECT_NE(eval(run, "location.search").get<std::string>().find("frame=0"), std::string::npos);

  // Compare: a second study of the same runs (reused at once) beside the first.
  const std::string id2 =
      submit(tiny_study("browser-A-again", "[0.0, 0.5]", 0.05, 0.02), "b-2").study().id();
  ASSERT_EQ(wait_study_ended(id2, 30s).state(), v1::RUN_STATE_SUCCEEDED);
  const std::string compare = open("/compare?studies=" + id + "," + id2);
  EXPECT_EQ(counts(compare, "compare-q_over_p"), (std::vector<int>{2, 2}));
  EXPECT_EQ(counts(compare, "compare-Z"), (std::vector<int>{2, 2}));
  // Its CSV holds one row per point, and the header.
  const std::string csv =
      eval(compare, "document.querySelector('[data-figure=\"compare-q_over_p\"]').csv()");
  EXPECT_EQ(count_of(csv, "\n"), 5) << csv;
  shot(compare, "compare");

  // Status: the server's metrics, with the store's counts.
  const std::string status = open("/status");
  const json by_state = eval(status,
                             "Object.fromEntries([...document.querySelectorAll('#runs-by-state "
                             "tbody tr')].map((r) => [r.children[0].textContent, "
                             "Number(r.children[1].textContent)]))");
  EXPECT_EQ(by_state["SUCCEEDED"], 4);
  EXPECT_EQ(by_state["QUEUED"], 0);
  EXPECT_GT(eval(status, "document.querySelectorAll('#rpc tbody tr').length").get<int>(), 3);
  shot(status, "status");
}

TEST_F(DashboardBrowserTest, AStudyOfAHundredRunsLoads) {
  ASSERT_NO_FATAL_FAILURE(start_all());
  std::string seeds = "[";
  for (int s = 1; s <= 50; ++s) {
    if (s > 1) seeds += ',';
    seeds += std::to_string(s);
  }
  seeds += "]";
  std::string json_text = tiny_study("hundred", "[0.0, 0.5]");
  json_text.insert(json_text.rfind('}'), ", \"seeds\": " + seeds);
  const std::string id = submit(json_text, "h-1").study().id();
  const auto start = std::chrono::steady_clock::now();
  const std::string tab = open("/studies/" + id);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(eval(tab, "document.querySelectorAll('#progress tbody tr').length"), 100);
  RecordProperty("study_page_ms", std::to_string(ms));
  std::printf("study page of 100 runs ready in %.0f ms\n", ms);
  const auto api_start = std::chrono::steady_clock::now();
  const json status = api("/api/status");
  std::printf(
      "metrics scrape %.2f ms (the dashboard's own timing), /api/status %.1f ms\n",
      status["metrics"]["scrape_ms"].get<double>(),
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - api_start)
          .count());
}

}  // namespace
}  // namespace granular::integration
