// The real StudyService and WorkerService (server/) in the test's own process, over a SQLite
// store and an artifact folder in a fresh temporary directory, listening on a free loopback
// port: the server's and the worker's libraries tested directly, without spawning programs.
#pragma once

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <random>
#include <string>

#include "db/store.hpp"
#include "granular/v1/service.grpc.pb.h"
#include "server/artifact_store.hpp"
#include "server/progress_board.hpp"
#include "server/study_service.hpp"
#include "server/worker_service.hpp"

namespace granular::testing {

class InProcessServer {
 public:
  explicit InProcessServer(server::LeaseSettings lease = {}, server::ServiceLimits limits = {})
      : dir_(fresh_dir()),
        store_(dir_ / "granular.db"),
        artifacts_(dir_ / "artifacts"),
        studies_(store_, artifacts_, board_, limits),
        workers_(store_, artifacts_, board_, lease) {
    grpc::ServerBuilder builder;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port_);
    builder.RegisterService(&studies_);
    builder.RegisterService(&workers_);
    server_ = builder.BuildAndStart();
    if (!server_ || port_ == 0) throw std::runtime_error("in-process server did not start");
    auto channel = grpc::CreateChannel("127.0.0.1:" + std::to_string(port_),
                                       grpc::InsecureChannelCredentials());
    study_stub_ = v1::StudyService::NewStub(channel);
    worker_stub_ = v1::WorkerService::NewStub(channel);
  }
  ~InProcessServer() {
    server_->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }
  InProcessServer(const InProcessServer&) = delete;
  InProcessServer& operator=(const InProcessServer&) = delete;

  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  const std::filesystem::path& dir() const { return dir_; }
  db::Store& store() { return store_; }
  server::StudyServiceImpl& studies() { return studies_; }
  server::WorkerServiceImpl& workers() { return workers_; }
  v1::StudyService::Stub& study_stub() { return *study_stub_; }
  v1::WorkerService::Stub& worker_stub() { return *worker_stub_; }

  // Submits a study in its JSON form through the real RPC; fails the test on an error.
  v1::SubmitStudyResponse submit(const std::string& json, const std::string& request_id = "") {
    v1::SubmitStudyRequest req;
    req.set_study_json(json);
    req.set_request_id(request_id);
    v1::SubmitStudyResponse resp;
    grpc::ClientContext ctx;
    const grpc::Status s = study_stub_->SubmitStudy(&ctx, req, &resp);
    EXPECT_TRUE(s.ok()) << s.error_message();
    return resp;
  }

 private:
  static std::filesystem::path fresh_dir() {
    std::random_device rd;
    const auto dir = std::filesystem::temp_directory_path() /
                     ("granular-inproc-" + std::to_string(rd()) + std::to_string(rd()));
    std::filesystem::create_directories(dir);
    return dir;
  }

  std::filesystem::path dir_;
  db::Store store_;
  server::ArtifactStore artifacts_;
  server::ProgressBoard board_;
  server::StudyServiceImpl studies_;
  server::WorkerServiceImpl workers_;
  int port_ = 0;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<v1::StudyService::Stub> study_stub_;
  std::unique_ptr<v1::WorkerService::Stub> worker_stub_;
};

}  // namespace granular::testing
