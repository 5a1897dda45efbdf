#include "server/worker_service.hpp"

#include <google/protobuf/util/json_util.h>
#include <spdlog/spdlog.h>

#include <fstream>

#include "db/errors.hpp"
#include "server/artifact_check.hpp"
#include "server/clock.hpp"
#include "server/proto_mapping.hpp"
#include "server/result_check.hpp"
#include "server/rpc_status.hpp"
#include "study/study_error.hpp"

namespace granular::server {

namespace {

constexpr std::size_t kChunkBytes = 1 << 20;

// Bounds on the text a worker sends (docs/service.md "Limits"): the store keeps it and every
// watcher of a study is sent it, so one worker must not be able to bloat either. Honest workers
// stay far below them (worker/server_link.cpp trims a failure's text to kMaxErrorBytes).
constexpr std::size_t kMaxIdBytes = 128;       // worker_id
constexpr std::size_t kMaxLabelBytes = 256;    // host, software_version, progress phase
constexpr std::size_t kMaxErrorBytes = 16384;  // FailRun error, progress last_error

grpc::Status bounded(const std::string& value, const std::string& field, std::size_t limit) {
  if (value.size() > limit)
    return invalid_argument(field, std::to_string(value.size()) +
                                       " bytes, more than the limit of " + std::to_string(limit));
  return grpc::Status::OK;
}

grpc::Status need(const std::string& value, const char* field) {
  if (value.empty()) return invalid_argument(field, "required");
  return bounded(value, field, kMaxIdBytes);
}

grpc::Status check_progress(const v1::RunProgress& p) {
  if (auto s = bounded(p.phase(), "progress.phase", kMaxLabelBytes); !s.ok()) return s;
  if (auto s = bounded(p.name(), "progress.name", kMaxLabelBytes); !s.ok()) return s;
  return bounded(p.last_error(), "progress.last_error", kMaxErrorBytes);
}

}  // namespace

WorkerServiceImpl::WorkerServiceImpl(db::Store& store, ArtifactStore& artifacts,
                                     ProgressBoard& board, LeaseSettings lease)
    : store_(store), artifacts_(artifacts), board_(board), lease_(lease) {}

grpc::Status WorkerServiceImpl::check_lease(const std::string& run_id,
                                            const std::string& worker_id) {
  const auto run = store_.get_run(run_id);
  if (!run) return not_found("run", run_id);
  if (run->state != db::RunState::Running || run->lease_owner.value_or("") != worker_id)
    return failed_precondition("LEASE", run_id,
                               "worker " + worker_id + " does not hold the lease of run " + run_id +
                                   " (state " + db::to_string(run->state) + ")");
  return grpc::Status::OK;
}

grpc::Status WorkerServiceImpl::RegisterWorker(grpc::ServerContext* ctx,
                                               const v1::RegisterWorkerRequest* req,
                                               v1::RegisterWorkerResponse* resp) {
  if (grpc::Status denied = access_->require(ctx, access::Role::Worker, "RegisterWorker");
      !denied.ok())
    return denied;
  try {
    if (auto s = need(req->worker_id(), "worker_id"); !s.ok()) return s;
    if (auto s = bounded(req->host(), "host", kMaxLabelBytes); !s.ok()) return s;
    if (auto s = bounded(req->software_version(), "software_version", kMaxLabelBytes); !s.ok())
      return s;
    store_.register_worker(req->worker_id(), req->host(), req->slots(), now_ms());
    resp->set_lease_seconds(int(lease_.lease.count() / 1000));
    resp->set_heartbeat_seconds(std::max(1, int(lease_.heartbeat.count() / 1000)));
    spdlog::info("worker {} on {} registered ({} slots, version {})", req->worker_id(), req->host(),
                 req->slots(), req->software_version());
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current();
  }
}

grpc::Status WorkerServiceImpl::ClaimRun(grpc::ServerContext* ctx, const v1::ClaimRunRequest* req,
                                         v1::ClaimRunResponse* resp) {
  if (grpc::Status denied = access_->require(ctx, access::Role::Worker, "ClaimRun"); !denied.ok())
    return denied;
  try {
    if (auto s = need(req->worker_id(), "worker_id"); !s.ok()) return s;
    const auto lease = store_.claim_run(req->worker_id(), lease_.lease.count(), now_ms());
    if (!lease) return grpc::Status::OK;
    v1::RunAssignment* a = resp->mutable_run();
    a->set_run_id(lease->run_id);
    a->set_study_id(lease->study_id);
    a->set_name(lease->name);
    google::protobuf::util::JsonParseOptions options;
    options.ignore_unknown_fields = true;
    const auto parsed =
        google::protobuf::util::JsonStringToMessage(lease->study_json, a->mutable_study(), options);
    if (!parsed.ok())
      throw std::runtime_error("stored study of run " + lease->run_id +
                               " does not parse: " + parsed.ToString());
    a->set_size_span(lease->size_span);
    a->set_seed(lease->seed);
    a->set_params_hash(lease->params_hash);
    a->set_params_text(lease->params_text);
    a->set_attempt(lease->attempt);
    a->set_has_checkpoint(lease->checkpoint.has_value() &&
                          std::filesystem::exists(lease->checkpoint->path));
    v1::RunProgress p;
    p.set_run_id(lease->run_id);
    p.set_name(lease->name);
    p.set_state(v1::RUN_STATE_RUNNING);
    p.set_phase("starting");
    p.set_worker(req->worker_id());
    board_.update(lease->run_id, p);
    spdlog::info("run {} ({}) leased to {} (attempt {}{})", lease->run_id, lease->name,
                 req->worker_id(), lease->attempt, a->has_checkpoint() ? ", resuming" : "");
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current();
  }
}

v1::HeartbeatResponse WorkerServiceImpl::beat(const std::string& run_id,
                                              const std::string& worker_id,
                                              const v1::RunProgress& progress) {
  const db::HeartbeatReply r =
      store_.heartbeat(run_id, worker_id, lease_.lease.count(), progress.strain(), now_ms());
  v1::HeartbeatResponse out;
  out.set_lease_ok(r.lease_ok);
  out.set_cancel(r.cancel);
  if (r.lease_ok) {
    v1::RunProgress p = progress;
    p.set_run_id(run_id);
    p.set_worker(worker_id);
    p.set_state(v1::RUN_STATE_RUNNING);
    board_.update(run_id, p);
  } else {
    board_.forget(run_id);
  }
  return out;
}

grpc::Status WorkerServiceImpl::Heartbeat(grpc::ServerContext* ctx, const v1::HeartbeatRequest* req,
                                          v1::HeartbeatResponse* resp) {
  if (grpc::Status denied = access_->require(ctx, access::Role::Worker, "Heartbeat"); !denied.ok())
    return denied;
  try {
    if (auto s = need(req->worker_id(), "worker_id"); !s.ok()) return s;
    if (auto s = check_progress(req->progress()); !s.ok()) return s;
    if (!store_.get_run(req->run_id())) return not_found("run", req->run_id());
    *resp = beat(req->run_id(), req->worker_id(), req->progress());
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current();
  }
}

grpc::Status WorkerServiceImpl::ReportMetrics(grpc::ServerContext* ctx,
                                              const v1::ReportMetricsRequest* req,
                                              v1::HeartbeatResponse* resp) {
  if (grpc::Status denied = access_->require(ctx, access::Role::Worker, "ReportMetrics");
      !denied.ok())
    return denied;
  try {
    if (auto s = need(req->worker_id(), "worker_id"); !s.ok()) return s;
    if (auto s = check_progress(req->progress()); !s.ok()) return s;
    if (!store_.get_run(req->run_id())) return not_found("run", req->run_id());
    std::vector<db::MetricRow> rows;
    rows.reserve(std::size_t(req->rows_size()));
    for (const v1::MetricRow& m : req->rows())
      rows.push_back(from_proto(m));
    try {
      store_.append_metrics(req->run_id(), req->worker_id(), rows, now_ms());
    } catch (const db::LeaseLost&) {
      resp->set_lease_ok(false);
      board_.forget(req->run_id());
      return grpc::Status::OK;
    }
    // Rows prove the worker alive: they extend the lease like a heartbeat.
    *resp = beat(req->run_id(), req->worker_id(), req->progress());
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current();
  }
}

grpc::Status WorkerServiceImpl::UploadArtifact(grpc::ServerContext* ctx,
                                               grpc::ServerReader<v1::ArtifactChunk>* reader,
                                               v1::UploadArtifactResponse* resp) {
  if (grpc::Status denied = access_->require(ctx, access::Role::Worker, "UploadArtifact");
      !denied.ok())
    return denied;
  try {
    v1::ArtifactChunk chunk;
    if (!reader->Read(&chunk) || !chunk.has_header())
      return invalid_argument("header", "an upload starts with its header");
    const v1::ArtifactHeader h = chunk.header();
    if (auto s = need(h.worker_id(), "header.worker_id"); !s.ok()) return s;
    if (!ArtifactStore::known_kind(h.kind()))
      return invalid_argument("header.kind",
                              "unknown artifact kind \"" + h.kind() + "\" (archive or checkpoint)");
    if (auto s = check_lease(h.run_id(), h.worker_id()); !s.ok()) return s;
    std::unique_ptr<ArtifactStore::Upload> upload;
    try {
      upload = artifacts_.begin(h.run_id(), h.kind(), h.size(), h.sha256());
    } catch (const std::invalid_argument& e) {
      return invalid_argument("header", e.what());
    }
    while (reader->Read(&chunk)) {
      if (chunk.part_case() != v1::ArtifactChunk::kData)
        return invalid_argument("data", "a second header in one upload");
      try {
        upload->write(chunk.data());
      } catch (const std::invalid_argument& e) {
        return invalid_argument("data", e.what());
      }
    }
    try {
      upload->seal();
    } catch (const std::invalid_argument& e) {
      return invalid_argument("data", e.what());
    }
    // The bytes are as sent; whether they are this run's archive or checkpoint is checked
    // before they replace anything (a refused upload leaves the stored file in place).
    const std::optional<db::RunRecord> run = store_.get_run(h.run_id());
    if (!run) return not_found("run", h.run_id());
    // The worker sends no heartbeat while it waits for this call: the lease is renewed before
    // the check, which takes at most half a lease (server/main.cpp).
    if (!store_
             .heartbeat(h.run_id(), h.worker_id(), lease_.lease.count(), run->progress_strain,
                        now_ms())
             .lease_ok) {
      const grpc::Status lost = check_lease(h.run_id(), h.worker_id());
      return lost.ok() ? failed_precondition("LEASE", h.run_id(),
                                             "the lease of run " + h.run_id() + " ended")
                       : lost;
    }
    check_artifact(upload->staged_path(), h.kind(), *run, verify_);
    // The lease may have moved on while the bytes travelled: the file replaces the previous
    // version only if the lease is still held, so a worker that lost its run cannot replace the
    // new owner's checkpoint or archive (a refused upload leaves nothing behind). One upload at
    // a time between the check and the record, so the file in place is always the one recorded.
    std::lock_guard lock(commit_mutex_);
    if (auto s = check_lease(h.run_id(), h.worker_id()); !s.ok()) return s;
    const std::filesystem::path path = upload->commit();
    store_.put_artifact(h.run_id(), h.kind(), path.string(), h.size(), h.sha256(), now_ms());
    resp->set_size(h.size());
    resp->set_sha256(h.sha256());
    spdlog::debug("run {}: {} stored ({} bytes)", h.run_id(), h.kind(), h.size());
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current();
  }
}

grpc::Status WorkerServiceImpl::DownloadArtifact(grpc::ServerContext* ctx,
                                                 const v1::DownloadArtifactRequest* req,
                                                 grpc::ServerWriter<v1::ArtifactChunk>* writer) {
  // Archives are read by readers and by workers (a resumed run downloads its checkpoint).
  if (grpc::Status denied = access_->require_any(ctx, {access::Role::Reader, access::Role::Worker},
                                                 "DownloadArtifact");
      !denied.ok())
    return denied;
  try {
    if (!store_.get_run(req->run_id())) return not_found("run", req->run_id());
    const auto artifact = store_.get_artifact(req->run_id(), req->kind());
    if (!artifact || !std::filesystem::exists(artifact->path))
      return not_found("artifact", req->run_id() + "/" + req->kind());
    std::ifstream in(artifact->path, std::ios::binary);
    if (!in) return grpc::Status(grpc::StatusCode::INTERNAL, "cannot read " + artifact->path);
    v1::ArtifactChunk chunk;
    v1::ArtifactHeader* h = chunk.mutable_header();
    h->set_run_id(req->run_id());
    h->set_kind(req->kind());
    h->set_size(artifact->size);
    h->set_sha256(artifact->sha256);
    if (!writer->Write(chunk)) return grpc::Status(grpc::StatusCode::CANCELLED, "client left");
    std::string buffer(kChunkBytes, '\0');
    while (in) {
      in.read(buffer.data(), std::streamsize(buffer.size()));
      const auto got = static_cast<std::size_t>(in.gcount());
      if (got == 0) break;
      chunk.Clear();
      chunk.set_data(buffer.data(), got);
      if (!writer->Write(chunk)) return grpc::Status(grpc::StatusCode::CANCELLED, "client left");
    }
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current();
  }
}

grpc::Status WorkerServiceImpl::CompleteRun(grpc::ServerContext* ctx,
                                            const v1::CompleteRunRequest* req,
                                            v1::CompleteRunResponse*) {
  if (grpc::Status denied = access_->require(ctx, access::Role::Worker, "CompleteRun");
      !denied.ok())
    return denied;
  try {
    if (auto s = need(req->worker_id(), "worker_id"); !s.ok()) return s;
    // A worker that lost the run hears so first, not about its result.
    if (auto s = check_lease(req->run_id(), req->worker_id()); !s.ok()) return s;
    check_result(req->result());  // nothing out of range is stored, or reused by another study
    // Nor anything that the run's archive does not back.
    const std::optional<db::Artifact> archive = store_.get_artifact(req->run_id(), "archive");
    if (!archive)
      throw StudyError("archive", "run " + req->run_id() +
                                      " has no archive: upload the finished archive before "
                                      "the result");
    check_result_against_archive(req->result(), archive->path);
    store_.complete_run(req->run_id(), req->worker_id(), from_proto(req->result()), now_ms());
    board_.forget(req->run_id());
    spdlog::info("run {} completed by {}: q/p {:.4f} +- {:.4f}, nu {:.4f}", req->run_id(),
                 req->worker_id(), req->result().q_over_p().mean(), req->result().q_over_p().std(),
                 req->result().solid_fraction().mean());
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current();
  }
}

grpc::Status WorkerServiceImpl::FailRun(grpc::ServerContext* ctx, const v1::FailRunRequest* req,
                                        v1::CompleteRunResponse*) {
  if (grpc::Status denied = access_->require(ctx, access::Role::Worker, "FailRun"); !denied.ok())
    return denied;
  try {
    if (auto s = need(req->worker_id(), "worker_id"); !s.ok()) return s;
    if (auto s = bounded(req->error(), "error", kMaxErrorBytes); !s.ok()) return s;
    if (!store_.get_run(req->run_id())) return not_found("run", req->run_id());
    const db::RunState state =
        store_.fail_run(req->run_id(), req->worker_id(), req->error(), now_ms(), req->permanent());
    board_.forget(req->run_id());
    spdlog::warn("run {} failed on {}: {} (now {})", req->run_id(), req->worker_id(), req->error(),
                 db::to_string(state));
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current();
  }
}

}  // namespace granular::server
