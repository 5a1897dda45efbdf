// The client's calls against an in-test StudyService on 127.0.0.1 (a port the system picks):
// the paging loops of `list` and `series`, the consumption and reconnection of `watch`, and
// errors with details arriving over the wire. The real server's behaviour is tested with the
// server; this fake only answers what each test sets up.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include "client/connection.hpp"
#include "client/result_commands.hpp"
#include "client/rpc_error.hpp"
#include "client/study_commands.hpp"
#include "client/watch_command.hpp"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"
#include "granular/v1/service.grpc.pb.h"

namespace granular::client {
namespace {

namespace v1 = granular::v1;
using std::chrono::milliseconds;

v1::StudyRecord study_record(const std::string& id) {
  v1::StudyRecord s;
  s.set_id(id);
  s.mutable_study()->set_name("name of " + id);
  s.mutable_study()->set_case_(v1::Study::B);
  s.set_state(v1::RUN_STATE_RUNNING);
  s.mutable_counts()->set_succeeded(1);
  s.mutable_counts()->set_running(2);
  return s;
}

grpc::Status not_found(const std::string& type, const std::string& name) {
  google::rpc::ResourceInfo info;
  info.set_resource_type(type);
  info.set_resource_name(name);
  google::rpc::Status rich;
  rich.set_code(grpc::StatusCode::NOT_FOUND);
  rich.set_message(type + " not found");
  rich.add_details()->PackFrom(info);
  return grpc::Status(grpc::StatusCode::NOT_FOUND, rich.message(), rich.SerializeAsString());
}

class FakeStudyService final : public v1::StudyService::Service {
 public:
  // ListStudies: 5 studies in pages of the requested size (2 when not given); the token is
  // the index of the page's first study.
  grpc::Status ListStudies(grpc::ServerContext*, const v1::ListStudiesRequest* request,
                           v1::ListStudiesResponse* response) override {
    std::lock_guard lock(mutex);
    list_requests.push_back(*request);
    const int size = request->page_size() > 0 ? request->page_size() : 2;
    const int first = request->page_token().empty() ? 0 : std::stoi(request->page_token());
    for (int i = first; i < std::min(first + size, 5); ++i)
      *response->add_studies() = study_record("st-" + std::to_string(i));
    if (first + size < 5) response->set_next_page_token(std::to_string(first + size));
    return grpc::Status::OK;
  }

  // GetSeries: `series_rows` rows with step = index, in pages of the requested size.
  grpc::Status GetSeries(grpc::ServerContext*, const v1::GetSeriesRequest* request,
                         v1::GetSeriesResponse* response) override {
    std::lock_guard lock(mutex);
    series_requests.push_back(*request);
    if (request->run_id() != "run-1") return not_found("run", request->run_id());
    const int first = request->page_token().empty() ? 0 : std::stoi(request->page_token());
    const int end = std::min(first + request->page_size(), series_rows);
    for (int i = first; i < end; ++i) {
      v1::MetricRow* row = response->add_rows();
      row->set_step(i);
      row->set_strain(0.5 * i);
    }
    if (end < series_rows) response->set_next_page_token(std::to_string(end));
    return grpc::Status::OK;
  }

  grpc::Status GetStudy(grpc::ServerContext*, const v1::GetStudyRequest* request,
                        v1::StudyRecord*) override {
    return not_found("study", request->id());
  }

  grpc::Status SubmitStudy(grpc::ServerContext*, const v1::SubmitStudyRequest* request,
                           v1::SubmitStudyResponse* response) override {
    std::lock_guard lock(mutex);
    submit_requests.push_back(*request);
    *response->mutable_study() = study_record("st-new");
    v1::RunRecord* run = response->add_runs();
    run->set_id("run-new");
    run->set_name("B-S0.000-seed1");
    run->set_state(v1::RUN_STATE_SUCCEEDED);
    run->set_reused_from("run-old");
    return grpc::Status::OK;
  }

  // WatchStudy: the next script of `watch_scripts` (one per call); a script writes its events
  // and returns the status that ends the stream.
  grpc::Status WatchStudy(grpc::ServerContext*, const v1::WatchStudyRequest* request,
                          grpc::ServerWriter<v1::StudyEvent>* writer) override {
    std::function<grpc::Status(grpc::ServerWriter<v1::StudyEvent>*)> script;
    {
      std::lock_guard lock(mutex);
      watch_ids.push_back(request->id());
      if (watch_scripts.empty()) return not_found("study", request->id());
      script = watch_scripts.front();
      watch_scripts.erase(watch_scripts.begin());
    }
    return script(writer);
  }

  std::mutex mutex;
  std::vector<v1::ListStudiesRequest> list_requests;
  std::vector<v1::GetSeriesRequest> series_requests;
  std::vector<v1::SubmitStudyRequest> submit_requests;
  int series_rows = 0;
  std::vector<std::function<grpc::Status(grpc::ServerWriter<v1::StudyEvent>*)>> watch_scripts;
  std::vector<std::string> watch_ids;
};

class ClientFakeServer : public ::testing::Test {
 protected:
  void SetUp() override {
    grpc::ServerBuilder builder;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port_);
    builder.RegisterService(&service_);
    server_ = builder.BuildAndStart();
    ASSERT_TRUE(server_);
    ASSERT_GT(port_, 0);
    connection_ = std::make_unique<Connection>("127.0.0.1:" + std::to_string(port_),
                                               std::chrono::seconds(10));
  }
  void TearDown() override {
    if (server_) server_->Shutdown(std::chrono::system_clock::now() + milliseconds(500));
  }

  FakeStudyService service_;
  int port_ = 0;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<Connection> connection_;
  std::ostringstream out_, err_;
};

int count_lines(const std::string& text, const std::string& needle) {
  int n = 0;
  for (auto at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1))
    ++n;
  return n;
}

TEST_F(ClientFakeServer, ListAllFollowsEveryPage) {
  ListArgs args;
  args.all = true;
  args.page_size = 2;
  args.filter = "state=RUNNING";
  ASSERT_EQ(list_studies(*connection_, args, out_, err_), 0);
  ASSERT_EQ(service_.list_requests.size(), 3U);
  EXPECT_EQ(service_.list_requests[0].page_token(), "");
  EXPECT_EQ(service_.list_requests[1].page_token(), "2");
  EXPECT_EQ(service_.list_requests[2].page_token(), "4");
  for (const auto& r : service_.list_requests) {
    EXPECT_EQ(r.page_size(), 2);
    EXPECT_EQ(r.filter(), "state=RUNNING");
  }
  const std::string text = out_.str();
  for (int i = 0; i < 5; ++i)
    EXPECT_EQ(count_lines(text, "\nst-" + std::to_string(i) + " "), 1) << text;
  EXPECT_NE(text.find("name of st-3"), std::string::npos);
  EXPECT_NE(text.find("1/3"), std::string::npos);  // succeeded / total
  EXPECT_EQ(count_lines(text, "\n"), 6);           // header and 5 studies
  EXPECT_EQ(err_.str(), "");
}

TEST_F(ClientFakeServer, ListOnePageSaysHowToGetTheNext) {
  ListArgs args;
  ASSERT_EQ(list_studies(*connection_, args, out_, err_), 0);
  ASSERT_EQ(service_.list_requests.size(), 1U);
  EXPECT_EQ(count_lines(out_.str(), "\n"), 3);
  EXPECT_EQ(err_.str(), "more studies: --all, or --page-token 2\n");

  args.page_token = "4";
  args.json = true;
  std::ostringstream out;
  ASSERT_EQ(list_studies(*connection_, args, out, err_), 0);
  EXPECT_NE(out.str().find("\"id\": \"st-4\""), std::string::npos) << out.str();
}

TEST_F(ClientFakeServer, SeriesPagesIntoOneCsv) {
  service_.series_rows = 25;
  SeriesArgs args;
  args.run_id = "run-1";
  args.page_size = 10;
  ASSERT_EQ(write_series(*connection_, args, out_, err_), 0);
  ASSERT_EQ(service_.series_requests.size(), 3U);
  EXPECT_EQ(service_.series_requests[2].page_token(), "20");
  std::istringstream in(out_.str());
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);)
    lines.push_back(l);
  ASSERT_EQ(lines.size(), 26U);
  EXPECT_EQ(lines[0].substr(0, 33), "step,strain,time,solid_fraction,s");
  EXPECT_EQ(lines[1], "0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0");
  EXPECT_EQ(lines[25].substr(0, 8), "24,12,0,");
}

TEST_F(ClientFakeServer, SeriesOfAnUnknownRunIsNotFoundWithItsDetail) {
  SeriesArgs args;
  args.run_id = "run-x";
  try {
    write_series(*connection_, args, out_, err_);
    FAIL() << "no error";
  } catch (const RpcError& e) {
    EXPECT_EQ(exit_code_for(e.status().error_code()), 2);
    EXPECT_EQ(render_status(e.status(), connection_->address()),
              "error: NOT_FOUND: run not found\n  run run-x not found\n");
  }
}

TEST_F(ClientFakeServer, ShowOfAMissingStudyIsNotFound) {
  ShowArgs args;
  args.id = "st-nope";
  try {
    show_record(*connection_, args, out_, err_);
    FAIL() << "no error";
  } catch (const RpcError& e) {
    EXPECT_EQ(render_status(e.status(), ""),
              "error: NOT_FOUND: study not found\n  study st-nope not found\n");
  }
  args.id = "nope";
  try {
    show_record(*connection_, args, out_, err_);
    FAIL() << "no error";
  } catch (const ClientError& e) {
    EXPECT_EQ(e.exit_code(), 2);
  }
}

TEST_F(ClientFakeServer, SubmitSendsTheFileTextWithAFreshIdEachTime) {
  const std::string path = ::testing::TempDir() + "/client_submit_study.json";
  const std::string text = "{\"case\": \"B\", \"sizeSpans\": [0]}\n";
  std::ofstream(path) << text;
  SubmitArgs args;
  args.path = path;
  ASSERT_EQ(submit_study(*connection_, args, out_, err_), 0);
  ASSERT_EQ(submit_study(*connection_, args, out_, err_), 0);
  args.request_id = "retry-7";
  ASSERT_EQ(submit_study(*connection_, args, out_, err_), 0);
  std::remove(path.c_str());

  ASSERT_EQ(service_.submit_requests.size(), 3U);
  EXPECT_EQ(service_.submit_requests[0].study_json(), text);
  EXPECT_EQ(service_.submit_requests[0].request_id().substr(0, 4), "cli-");
  EXPECT_EQ(service_.submit_requests[0].request_id().size(), 36U);
  EXPECT_NE(service_.submit_requests[0].request_id(), service_.submit_requests[1].request_id());
  EXPECT_EQ(service_.submit_requests[2].request_id(), "retry-7");
  EXPECT_NE(out_.str().find("study st-new \"name of st-new\": 1 run\n"), std::string::npos);
  EXPECT_NE(out_.str().find("reused from run-old"), std::string::npos);
}

TEST_F(ClientFakeServer, SubmitOfAMissingFileNamesThePathAndSendsNothing) {
  SubmitArgs args;
  args.path = "/nonexistent/study.json";
  try {
    submit_study(*connection_, args, out_, err_);
    FAIL() << "no error";
  } catch (const ClientError& e) {
    EXPECT_EQ(e.exit_code(), 2);
    EXPECT_EQ(std::string(e.what()),
              "cannot read /nonexistent/study.json: No such file or directory");
  }
  EXPECT_TRUE(service_.submit_requests.empty());
}

// An event of study st-w with one run; `final` ends the watch.
v1::StudyEvent watch_event(v1::RunState run_state, bool final) {
  v1::StudyEvent e;
  e.mutable_study()->set_id("st-w");
  e.mutable_study()->set_state(run_state);
  v1::RunProgress* p = e.add_runs();
  p->set_run_id("run-w");
  p->set_name("w");
  p->set_state(run_state);
  p->set_target_strain(1.0);
  auto* c = e.mutable_study()->mutable_counts();
  if (run_state == v1::RUN_STATE_RUNNING) c->set_running(1);
  if (run_state == v1::RUN_STATE_SUCCEEDED) c->set_succeeded(1);
  if (run_state == v1::RUN_STATE_FAILED) c->set_failed(1);
  if (run_state == v1::RUN_STATE_FAILED) p->set_last_error("solver diverged");
  e.set_final(final);
  return e;
}

WatchOptions fast_lines() {
  WatchOptions o;
  o.mode = WatchOptions::Mode::Lines;
  o.line_interval = milliseconds(0);
  o.initial_backoff = milliseconds(10);
  o.max_backoff = milliseconds(40);
  o.retry_for = milliseconds(3000);
  return o;
}

TEST_F(ClientFakeServer, WatchReadsUntilTheFinalEventAndExitsZeroOnSuccess) {
  service_.watch_scripts.push_back([](grpc::ServerWriter<v1::StudyEvent>* w) {
    w->Write(watch_event(v1::RUN_STATE_RUNNING, false));
    w->Write(watch_event(v1::RUN_STATE_SUCCEEDED, true));
    return grpc::Status::OK;
  });
  EXPECT_EQ(watch_study(*connection_, "st-w", fast_lines(), err_), 0);
  EXPECT_EQ(service_.watch_ids, std::vector<std::string>{"st-w"});
  EXPECT_NE(err_.str().find("run w: RUNNING -> SUCCEEDED"), std::string::npos) << err_.str();
  EXPECT_NE(err_.str().find("study st-w SUCCEEDED: 0 queued, 0 running, 1 succeeded"),
            std::string::npos);
}

TEST_F(ClientFakeServer, WatchExitsOneWhenARunFailed) {
  service_.watch_scripts.push_back([](grpc::ServerWriter<v1::StudyEvent>* w) {
    w->Write(watch_event(v1::RUN_STATE_FAILED, true));
    return grpc::Status::OK;
  });
  EXPECT_EQ(watch_study(*connection_, "st-w", fast_lines(), err_), 1);
  EXPECT_NE(err_.str().find("run w failed: solver diverged"), std::string::npos) << err_.str();
}

TEST_F(ClientFakeServer, WatchReconnectsWhenTheStreamBreaksOrEndsEarly) {
  service_.watch_scripts.push_back([](grpc::ServerWriter<v1::StudyEvent>* w) {
    w->Write(watch_event(v1::RUN_STATE_RUNNING, false));
    return grpc::Status(grpc::StatusCode::UNAVAILABLE, "server restarting");
  });
  service_.watch_scripts.push_back([](grpc::ServerWriter<v1::StudyEvent>* w) {
    w->Write(watch_event(v1::RUN_STATE_RUNNING, false));
    return grpc::Status::OK;  // ended without the final event
  });
  service_.watch_scripts.push_back([](grpc::ServerWriter<v1::StudyEvent>* w) {
    w->Write(watch_event(v1::RUN_STATE_SUCCEEDED, true));
    return grpc::Status::OK;
  });
  EXPECT_EQ(watch_study(*connection_, "st-w", fast_lines(), err_), 0);
  EXPECT_EQ(service_.watch_ids.size(), 3U);
  EXPECT_EQ(count_lines(err_.str(), "lost ("), 2) << err_.str();
  EXPECT_NE(err_.str().find("lost (server restarting)"), std::string::npos);
}

TEST_F(ClientFakeServer, WatchOfAnUnknownStudyFailsAtOnce) {
  // No script: the fake answers NOT_FOUND, which is not retried.
  try {
    watch_study(*connection_, "st-none", fast_lines(), err_);
    FAIL() << "no error";
  } catch (const RpcError& e) {
    EXPECT_EQ(e.status().error_code(), grpc::StatusCode::NOT_FOUND);
  }
  EXPECT_EQ(service_.watch_ids.size(), 1U);
}

TEST(ClientNoServer, WatchGivesUpAfterRetryForAndUnaryCallsAreUnavailable) {
  // A port that was just free: bind a server, note its port, shut it down.
  int port = 0;
  {
    FakeStudyService service;
    grpc::ServerBuilder builder;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
    builder.RegisterService(&service);
    auto server = builder.BuildAndStart();
    ASSERT_TRUE(server);
    server->Shutdown();
  }
  Connection connection("127.0.0.1:" + std::to_string(port), std::chrono::seconds(5));
  std::ostringstream out, err;
  WatchOptions o = fast_lines();
  o.retry_for = milliseconds(300);
  const auto start = std::chrono::steady_clock::now();
  try {
    watch_study(connection, "st-w", o, err);
    FAIL() << "no error";
  } catch (const RpcError& e) {
    EXPECT_EQ(e.status().error_code(), grpc::StatusCode::UNAVAILABLE);
    EXPECT_EQ(exit_code_for(e.status().error_code()), 3);
  }
  EXPECT_GE(std::chrono::steady_clock::now() - start, milliseconds(300));
  EXPECT_GE(count_lines(err.str(), "retrying in"), 2) << err.str();

  try {
    list_studies(connection, ListArgs{}, out, err);
    FAIL() << "no error";
  } catch (const RpcError& e) {
    EXPECT_EQ(e.status().error_code(), grpc::StatusCode::UNAVAILABLE);
    EXPECT_NE(render_status(e.status(), connection.address()).find(connection.address()),
              std::string::npos);
  }
}

}  // namespace
}  // namespace granular::client
