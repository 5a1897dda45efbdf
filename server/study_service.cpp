#include "server/study_service.hpp"

#include <google/protobuf/util/json_util.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <map>

#include "db/errors.hpp"
#include "server/clock.hpp"
#include "server/frame_queries.hpp"
#include "server/proto_mapping.hpp"
#include "server/rpc_status.hpp"
#include "study/study_json.hpp"
#include "study/study_runs.hpp"
#include "study/study_validation.hpp"

namespace granular::server {

namespace {

using namespace std::chrono_literals;

// Runs a SubmitStudy reply holds (SubmitStudyResponse.runs): the rest are ListRuns' to page.
constexpr std::size_t kSubmitReplyRuns = 1000;

// page_size as the list methods take it: 0 the default; negative or above the limit refused
// (a client asking for more than it can get should know, not find out from a short page).
int page_size(int requested, int fallback, int cap, const char* field) {
  if (requested < 0)
    throw StudyError(field, std::string(field) + " " + std::to_string(requested) + " is negative");
  if (requested > cap)
    throw StudyError(field, std::string(field) + " " + std::to_string(requested) +
                                " is above the limit of " + std::to_string(cap));
  if (requested == 0) return fallback;
  return requested;
}

// The store refuses a list query with "bad page_token ..." or "bad filter ..." (db/filter.cpp).
grpc::Status list_query_error(const std::invalid_argument& e) {
  const std::string what = e.what();
  return invalid_argument(what.rfind("bad page_token", 0) == 0 ? "page_token" : "filter", what);
}

double target_strain_of(const std::string& study_json) {
  v1::Study study;
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = true;
  if (!google::protobuf::util::JsonStringToMessage(study_json, &study, options).ok()) return 0.0;
  return study.target_strain();
}

bool terminal(db::RunState s) {
  return s == db::RunState::Succeeded || s == db::RunState::Failed || s == db::RunState::Cancelled;
}

const char* phase_of(db::RunState s) {
  switch (s) {
    case db::RunState::Queued:
      return "queued";
    case db::RunState::Running:
      return "running";
    case db::RunState::Succeeded:
      return "done";
    case db::RunState::Failed:
      return "failed";
    case db::RunState::Cancelled:
      return "cancelled";
  }
  return "";
}

}  // namespace

StudyServiceImpl::StudyServiceImpl(db::Store& store, const ArtifactStore& artifacts,
                                   ProgressBoard& board, ServiceLimits limits)
    : store_(store), artifacts_(artifacts), board_(board), limits_(limits) {}

v1::StudyRecord StudyServiceImpl::study_record(const std::string& id) {
  const auto study = store_.get_study(id);
  if (!study) throw db::NotFound("study " + id + " not found");
  return to_proto(study->summary, study->study_json);
}

std::vector<db::RunRecord> StudyServiceImpl::all_runs(const std::string& study_id) {
  std::vector<db::RunRecord> runs;
  db::ListQuery q;
  q.page_size = 1000;
  for (;;) {
    db::Page<db::RunRecord> page = store_.list_runs(study_id, q);
    runs.insert(runs.end(), page.items.begin(), page.items.end());
    if (page.next_page_token.empty()) return runs;
    q.page_token = page.next_page_token;
  }
}

grpc::Status StudyServiceImpl::SubmitStudy(grpc::ServerContext* ctx,
                                           const v1::SubmitStudyRequest* req,
                                           v1::SubmitStudyResponse* resp) {
  if (grpc::Status denied = access_->require(ctx, access::Role::Submitter, "SubmitStudy");
      !denied.ok())
    return denied;
  try {
    if (req->request_id().size() > limits_.max_request_id_bytes)
      return invalid_argument(
          "request_id", "longer than " + std::to_string(limits_.max_request_id_bytes) + " bytes");
    v1::Study study;
    switch (req->source_case()) {
      case v1::SubmitStudyRequest::kStudy:
        study = req->study();
        break;
      case v1::SubmitStudyRequest::kStudyJson:
        if (req->study_json().size() > limits_.max_study_bytes)
          return invalid_argument("study_json", "the study is " +
                                                    std::to_string(req->study_json().size()) +
                                                    " bytes, more than the limit of " +
                                                    std::to_string(limits_.max_study_bytes));
        try {
          study = parse_study_json(req->study_json());
        } catch (const StudyError& e) {
          // Not JSON at all, or a message protobuf could not attribute: the text is at fault.
          return invalid_argument(e.field.empty() ? "study_json" : "study." + e.field, e.what());
        }
        break;
      default:
        return invalid_argument("study", "a study (message or study_json) is required");
    }
    std::vector<StudyRun> runs;
    try {
      runs = expand_study(study);
    } catch (const StudyError& e) {
      return invalid_argument(e.field.empty() ? "study" : "study." + e.field, e.what());
    }
    db::NewStudy ns;
    ns.request_id = req->request_id();
    ns.name = study.name();
    ns.study_json = study_to_json(with_defaults(study));
    ns.max_attempts = limits_.max_attempts;
    for (const StudyRun& r : runs)
      ns.runs.push_back({r.params.size_span, r.params.seed, r.name, canonical_run_hash(r.params),
                         canonical_run_text(r.params)});
    const db::SubmitOutcome out = store_.submit_study(ns, now_ms());
    *resp->mutable_study() = study_record(out.study_id);
    const double target = resp->study().study().target_strain();
    // The first runs only: a reply of 100 000 runs is 5 MB, over gRPC's default limit.
    for (std::size_t i = 0; i < std::min(out.run_ids.size(), kSubmitReplyRuns); ++i)
      if (auto r = store_.get_run(out.run_ids[i])) *resp->add_runs() = to_proto(*r, target);
    resp->set_run_count(static_cast<std::int32_t>(out.run_ids.size()));
    resp->set_existed(out.existed);
    board_.touch();
    spdlog::info("study {} \"{}\": {} runs{}{}", out.study_id, ns.name, out.run_ids.size(),
                 out.existed ? " (request id seen before)" : "",
                 out.reused ? ", " + std::to_string(out.reused) + " reused" : "");
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current("study");
  }
}

grpc::Status StudyServiceImpl::GetStudy(grpc::ServerContext* ctx, const v1::GetStudyRequest* req,
                                        v1::StudyRecord* resp) {
  if (grpc::Status denied = access_->require(ctx, access::Role::Reader, "GetStudy"); !denied.ok())
    return denied;
  try {
    const auto study = store_.get_study(req->id());
    if (!study) return not_found("study", req->id());
    *resp = to_proto(study->summary, study->study_json);
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current();
  }
}

grpc::Status StudyServiceImpl::ListStudies(grpc::ServerContext* ctx,
                                           const v1::ListStudiesRequest* req,
                                           v1::ListStudiesResponse* resp) {
  if (grpc::Status denied = access_->require(ctx, access::Role::Reader, "ListStudies");
      !denied.ok())
    return denied;
  try {
    db::ListQuery q;
    q.page_size = page_size(req->page_size(), 50, 1000, "page_size");
    q.page_token = req->page_token();
    q.filter = req->filter();
    db::Page<db::StudySummary> page;
    try {
      page = store_.list_studies(q);
    } catch (const std::invalid_argument& e) {
      return list_query_error(e);
    }
    for (const db::StudySummary& s : page.items) {
      const auto study = store_.get_study(s.id);
      *resp->add_studies() = to_proto(s, study ? study->study_json : "");
    }
    resp->set_next_page_token(page.next_page_token);
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current();
  }
}

grpc::Status StudyServiceImpl::CancelStudy(grpc::ServerContext* ctx,
                                           const v1::CancelStudyRequest* req,
                                           v1::StudyRecord* resp) {
  if (grpc::Status denied = access_->require(ctx, access::Role::Submitter, "CancelStudy");
      !denied.ok())
    return denied;
  try {
    if (!store_.get_study(req->id())) return not_found("study", req->id());
    const int now_cancelled = store_.cancel_study(req->id(), now_ms());
    spdlog::info("study {}: cancel requested ({} queued runs cancelled)", req->id(), now_cancelled);
    board_.touch();
    *resp = study_record(req->id());
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current();
  }
}

grpc::Status StudyServiceImpl::GetRun(grpc::ServerContext* ctx, const v1::GetRunRequest* req,
                                      v1::RunRecord* resp) {
  if (grpc::Status denied = access_->require(ctx, access::Role::Reader, "GetRun"); !denied.ok())
    return denied;
  try {
    const auto run = store_.get_run(req->id());
    if (!run) return not_found("run", req->id());
    const auto study = store_.get_study(run->study_id);
    *resp = to_proto(*run, study ? target_strain_of(study->study_json) : 0.0);
    if (auto p = board_.get(run->id); p && run->state == db::RunState::Running)
      resp->set_progress_strain(p->strain());
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current();
  }
}

grpc::Status StudyServiceImpl::ListRuns(grpc::ServerContext* ctx, const v1::ListRunsRequest* req,
                                        v1::ListRunsResponse* resp) {
  if (grpc::Status denied = access_->require(ctx, access::Role::Reader, "ListRuns"); !denied.ok())
    return denied;
  try {
    const auto study = store_.get_study(req->study_id());
    if (!study) return not_found("study", req->study_id());
    db::ListQuery q;
    q.page_size = page_size(req->page_size(), 100, 1000, "page_size");
    q.page_token = req->page_token();
    q.filter = req->filter();
    db::Page<db::RunRecord> page;
    try {
      page = store_.list_runs(req->study_id(), q);
    } catch (const std::invalid_argument& e) {
      return list_query_error(e);
    }
    const double target = target_strain_of(study->study_json);
    for (const db::RunRecord& r : page.items)
      *resp->add_runs() = to_proto(r, target);
    resp->set_next_page_token(page.next_page_token);
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current();
  }
}

v1::StudyEvent StudyServiceImpl::study_event(const std::string& id) {
  v1::StudyEvent event;
  *event.mutable_study() = study_record(id);
  const double target = event.study().study().target_strain();
  bool open = false;
  for (const db::RunRecord& r : all_runs(id)) {
    v1::RunProgress* p = event.add_runs();
    const auto live = r.state == db::RunState::Running ? board_.get(r.id) : std::nullopt;
    if (live) *p = *live;
    p->set_run_id(r.id);
    p->set_name(r.name);
    p->set_state(to_proto(r.state));
    p->set_target_strain(target);
    if (!live) {
      p->set_phase(phase_of(r.state));
      p->set_strain(r.state == db::RunState::Succeeded ? target : r.progress_strain);
      if (r.state == db::RunState::Running) p->set_worker(r.lease_owner.value_or(""));
    }
    p->set_last_error(r.last_error.value_or(""));
    open = open || !terminal(r.state);
  }
  event.set_final(!open);
  return event;
}

grpc::Status StudyServiceImpl::WatchStudy(grpc::ServerContext* ctx,
                                          const v1::WatchStudyRequest* req,
                                          grpc::ServerWriter<v1::StudyEvent>* writer) {
  if (grpc::Status denied = access_->require(ctx, access::Role::Reader, "WatchStudy"); !denied.ok())
    return denied;
  try {
    if (!store_.get_study(req->id())) return not_found("study", req->id());
    std::uint64_t seen = board_.version();
    std::string last;
    auto last_write = std::chrono::steady_clock::now();
    while (!ctx->IsCancelled()) {
      const v1::StudyEvent event = study_event(req->id());
      std::string bytes = event.SerializeAsString();
      // An unchanged state is resent now and then, so a client can tell a live stream.
      if (bytes != last || std::chrono::steady_clock::now() - last_write > 10s) {
        if (!writer->Write(event)) break;
        last = std::move(bytes);
        last_write = std::chrono::steady_clock::now();
      }
      if (event.final()) break;
      // Woken by any report or state change; the timeout also catches expired leases.
      seen = board_.wait_change(seen, 1s);
    }
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current();
  }
}

grpc::Status StudyServiceImpl::GetResults(grpc::ServerContext* ctx,
                                          const v1::GetResultsRequest* req,
                                          v1::GetResultsResponse* resp) {
  if (grpc::Status denied = access_->require(ctx, access::Role::Reader, "GetResults"); !denied.ok())
    return denied;
  try {
    const auto study = store_.get_study(req->study_id());
    if (!study) return not_found("study", req->study_id());
    const double target = target_strain_of(study->study_json);
    for (const db::StudyResultRow& row : store_.results_of_study(req->study_id())) {
      if (row.result) {
        *resp->add_results() = to_proto(row);
      } else if (auto r = store_.get_run(row.run_id)) {
        *resp->add_pending() = to_proto(*r, target);
      }
    }
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current();
  }
}

grpc::Status StudyServiceImpl::GetSeries(grpc::ServerContext* ctx, const v1::GetSeriesRequest* req,
                                         v1::GetSeriesResponse* resp) {
  if (grpc::Status denied = access_->require(ctx, access::Role::Reader, "GetSeries"); !denied.ok())
    return denied;
  try {
    // The request's own fields first, then the store.
    const int size = page_size(req->page_size(), 1000, 100000, "page_size");
    if (!store_.get_run(req->run_id())) return not_found("run", req->run_id());
    std::int64_t from = 0;
    if (!req->page_token().empty()) {
      std::size_t used = 0;
      try {
        from = std::stoll(req->page_token(), &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != req->page_token().size() || from < 0)
        return invalid_argument("page_token",
                                "not a token of GetSeries: \"" + req->page_token() + "\"");
    }
    // One row more than asked tells whether another page follows.
    std::vector<db::MetricRow> rows = store_.series(req->run_id(), from, size + 1);
    if (int(rows.size()) > size) {
      resp->set_next_page_token(std::to_string(rows[std::size_t(size)].step));
      rows.resize(std::size_t(size));
    }
    for (const db::MetricRow& r : rows)
      *resp->add_rows() = to_proto(r);
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current();
  }
}

grpc::Status StudyServiceImpl::QueryFrame(grpc::ServerContext* ctx,
                                          const v1::QueryFrameRequest* req,
                                          v1::QueryFrameResponse* resp) {
  if (grpc::Status denied = access_->require(ctx, access::Role::Reader, "QueryFrame"); !denied.ok())
    return denied;
  try {
    const auto run = store_.get_run(req->run_id());
    if (!run) return not_found("run", req->run_id());
    const auto path = archive_of(store_, artifacts_, *run);
    *resp = query_frame(path, *req);
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current();
  }
}

grpc::Status StudyServiceImpl::GetPicture(grpc::ServerContext* ctx,
                                          const v1::GetPictureRequest* req,
                                          v1::GetPictureResponse* resp) {
  if (grpc::Status denied = access_->require(ctx, access::Role::Reader, "GetPicture"); !denied.ok())
    return denied;
  try {
    const auto run = store_.get_run(req->run_id());
    if (!run) return not_found("run", req->run_id());
    const auto path = archive_of(store_, artifacts_, *run);
    *resp = picture(path, *req);
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current();
  }
}

}  // namespace granular::server
