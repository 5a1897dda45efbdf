// Everything the dashboard shows, read from granular-server through the public StudyService
// (proto/granular/v1/service.proto), with the same address, token and TLS options as the CLI:
// the dashboard may run on another host than the server. Each method is one page's worth of
// reads, answered in the JSON form of proto_json.hpp; a failed call throws ReadError with the
// gRPC status.
#pragma once

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "access/channel.hpp"
#include "granular/v1/service.grpc.pb.h"

namespace granular::dashboard {

class ReadError : public std::runtime_error {
 public:
  ReadError(grpc::StatusCode code, const std::string& what)
      : std::runtime_error(what), code_(code) {}
  grpc::StatusCode code() const { return code_; }

 private:
  grpc::StatusCode code_;
};

// Which frame of a run's archive: the last, the one at a position, or the one nearest a strain.
struct FrameChoice {
  enum class Kind { Last, Index, Strain } kind = Kind::Last;
  int index = 0;
  double strain = 0.0;
};

class StudyReader {
 public:
  StudyReader(const std::string& address, const access::ClientSecurity& security,
              std::chrono::milliseconds timeout);

  const std::string& address() const { return address_; }
  v1::StudyService::Stub& stub() { return *stub_; }
  // A context with the unary deadline set.
  std::unique_ptr<grpc::ClientContext> context() const;

  // ListStudies: {studies, next_page_token}.
  nlohmann::json studies(const std::string& filter, int page_size, const std::string& page_token);
  // GetStudy and every page of ListRuns: {study, runs}.
  nlohmann::json study(const std::string& id);
  // GetStudy alone.
  v1::StudyRecord study_record(const std::string& id);
  // GetResults: {results, pending}.
  nlohmann::json results(const std::string& study_id);
  // GetRun: the run record.
  nlohmann::json run(const std::string& id);
  // Every page of GetSeries: {rows}.
  nlohmann::json series(const std::string& run_id);
  // QueryFrame with what "all": {frame_index, frame_count, strain, step, analysis} (the
  // analysis parsed from its JSON text).
  nlohmann::json frame(const std::string& run_id, const FrameChoice& frame, int bins);
  // GetPicture: the SVG text, and its frame and strain.
  struct Picture {
    std::string svg;
    int frame_index = 0;
    double strain = 0.0;
  };
  Picture picture(const std::string& run_id, const FrameChoice& frame, const std::string& colouring,
                  bool hide_forces);

 private:
  std::string address_;
  std::chrono::milliseconds timeout_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::StudyService::Stub> stub_;
};

// Throws ReadError for a status that is not OK, its message prefixed with the call's name.
void check(const grpc::Status& status, const char* call);

}  // namespace granular::dashboard
