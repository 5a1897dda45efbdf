// StudyService: what clients call. Thin over the store (db/), the artifact files and the
// analysis library; every method maps its exceptions through rpc_status.hpp.
#pragma once

#include <grpcpp/grpcpp.h>

#include "db/store.hpp"
#include "granular/v1/service.grpc.pb.h"
#include "server/access_check.hpp"
#include "server/artifact_store.hpp"
#include "server/progress_board.hpp"

namespace granular::server {

struct ServiceLimits {
  int max_attempts = 3;                   // per run, before it is failed
  std::size_t max_study_bytes = 1 << 20;  // the JSON text of one study
  std::size_t max_request_id_bytes = 128;
};

class StudyServiceImpl final : public v1::StudyService::Service {
 public:
  StudyServiceImpl(db::Store& store, const ArtifactStore& artifacts, ProgressBoard& board,
                   ServiceLimits limits);

  grpc::Status SubmitStudy(grpc::ServerContext*, const v1::SubmitStudyRequest*,
                           v1::SubmitStudyResponse*) override;
  grpc::Status GetStudy(grpc::ServerContext*, const v1::GetStudyRequest*,
                        v1::StudyRecord*) override;
  grpc::Status ListStudies(grpc::ServerContext*, const v1::ListStudiesRequest*,
                           v1::ListStudiesResponse*) override;
  grpc::Status CancelStudy(grpc::ServerContext*, const v1::CancelStudyRequest*,
                           v1::StudyRecord*) override;
  grpc::Status GetRun(grpc::ServerContext*, const v1::GetRunRequest*, v1::RunRecord*) override;
  grpc::Status ListRuns(grpc::ServerContext*, const v1::ListRunsRequest*,
                        v1::ListRunsResponse*) override;
  grpc::Status WatchStudy(grpc::ServerContext*, const v1::WatchStudyRequest*,
                          grpc::ServerWriter<v1::StudyEvent>*) override;
  grpc::Status GetResults(grpc::ServerContext*, const v1::GetResultsRequest*,
                          v1::GetResultsResponse*) override;
  grpc::Status GetSeries(grpc::ServerContext*, const v1::GetSeriesRequest*,
                         v1::GetSeriesResponse*) override;
  grpc::Status QueryFrame(grpc::ServerContext*, const v1::QueryFrameRequest*,
                          v1::QueryFrameResponse*) override;
  grpc::Status GetPicture(grpc::ServerContext*, const v1::GetPictureRequest*,
                          v1::GetPictureResponse*) override;

  // Who may call what (server/access_check.hpp); every call is allowed until this is set.
  void set_access(const AccessCheck& access) { access_ = &access; }

 private:
  v1::StudyRecord study_record(const std::string& id);
  v1::StudyEvent study_event(const std::string& id);
  std::vector<db::RunRecord> all_runs(const std::string& study_id);

  db::Store& store_;
  const AccessCheck* access_ = &kOpenAccess;
  const ArtifactStore& artifacts_;
  ProgressBoard& board_;
  ServiceLimits limits_;
};

}  // namespace granular::server
