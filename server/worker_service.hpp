// WorkerService: what workers call. Leases come from the store's queue; artifacts go to the
// artifact files and are recorded in the store; progress goes to the in-memory board.
#pragma once

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <mutex>

#include "db/store.hpp"
#include "granular/v1/service.grpc.pb.h"
#include "server/access_check.hpp"
#include "server/archive_verifier.hpp"
#include "server/artifact_store.hpp"
#include "server/progress_board.hpp"

namespace granular::server {

struct LeaseSettings {
  std::chrono::milliseconds lease{30000};     // a run is requeued this long after its last beat
  std::chrono::milliseconds heartbeat{5000};  // how often workers are told to beat
};

class WorkerServiceImpl final : public v1::WorkerService::Service {
 public:
  WorkerServiceImpl(db::Store& store, ArtifactStore& artifacts, ProgressBoard& board,
                    LeaseSettings lease);

  grpc::Status RegisterWorker(grpc::ServerContext*, const v1::RegisterWorkerRequest*,
                              v1::RegisterWorkerResponse*) override;
  grpc::Status ClaimRun(grpc::ServerContext*, const v1::ClaimRunRequest*,
                        v1::ClaimRunResponse*) override;
  grpc::Status Heartbeat(grpc::ServerContext*, const v1::HeartbeatRequest*,
                         v1::HeartbeatResponse*) override;
  grpc::Status ReportMetrics(grpc::ServerContext*, const v1::ReportMetricsRequest*,
                             v1::HeartbeatResponse*) override;
  grpc::Status UploadArtifact(grpc::ServerContext*, grpc::ServerReader<v1::ArtifactChunk>*,
                              v1::UploadArtifactResponse*) override;
  grpc::Status DownloadArtifact(grpc::ServerContext*, const v1::DownloadArtifactRequest*,
                                grpc::ServerWriter<v1::ArtifactChunk>*) override;
  grpc::Status CompleteRun(grpc::ServerContext*, const v1::CompleteRunRequest*,
                           v1::CompleteRunResponse*) override;
  grpc::Status FailRun(grpc::ServerContext*, const v1::FailRunRequest*,
                       v1::CompleteRunResponse*) override;

  // Who may call what (server/access_check.hpp); every call is allowed until this is set.
  void set_access(const AccessCheck& access) { access_ = &access; }
  // How uploaded archives are verified (server/archive_verifier.hpp); in this process until
  // set. granular-server sets a child process.
  void set_archive_verifier(ArchiveVerifier verify) { verify_ = std::move(verify); }

 private:
  // The run exists, is RUNNING and is leased to this worker; else the status to return.
  grpc::Status check_lease(const std::string& run_id, const std::string& worker_id);
  v1::HeartbeatResponse beat(const std::string& run_id, const std::string& worker_id,
                             const v1::RunProgress& progress);

  db::Store& store_;
  const AccessCheck* access_ = &kOpenAccess;
  ArtifactStore& artifacts_;
  ProgressBoard& board_;
  LeaseSettings lease_;
  ArchiveVerifier verify_ = in_process_verifier();
  std::mutex commit_mutex_;  // an upload's final lease check, file move and record
};

}  // namespace granular::server
