#include "dashboard/study_reader.hpp"

#include <utility>

#include "dashboard/proto_json.hpp"

namespace granular::dashboard {

namespace {

// A series page of 100 000 rows or a large picture exceeds gRPC's default 4 MiB receive limit;
// the server bounds what it sends.
constexpr int kMaxReceiveBytes = 256 * 1024 * 1024;
constexpr int kMaxReconnectBackoffMs = 5000;
constexpr int kRunsPage = 1000;
constexpr int kSeriesPage = 100000;

void select(v1::FrameSelector& selector, const FrameChoice& frame) {
  switch (frame.kind) {
    case FrameChoice::Kind::Last:
      selector.set_last(true);
      break;
    case FrameChoice::Kind::Index:
      selector.set_index(frame.index);
      break;
    case FrameChoice::Kind::Strain:
      selector.set_strain(frame.strain);
      break;
  }
}

// JSON text from the server parsed; null for text that is not JSON (empty included), which
// a page shows as missing rather than failing the whole reply.
nlohmann::json parse_or_null(const std::string& text) {
  nlohmann::json value = nlohmann::json::parse(text, nullptr, false);
  return value.is_discarded() ? nlohmann::json() : value;
}

}  // namespace

void check(const grpc::Status& status, const char* call) {
  if (!status.ok())
    throw ReadError(status.error_code(), std::string(call) + ": " + status.error_message());
}

StudyReader::StudyReader(const std::string& address, const access::ClientSecurity& security,
                         std::chrono::milliseconds timeout)
    : address_(address), timeout_(timeout) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(kMaxReceiveBytes);
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, kMaxReconnectBackoffMs);
  channel_ = access::make_channel(address_, security, args);
  stub_ = v1::StudyService::NewStub(channel_);
}

std::unique_ptr<grpc::ClientContext> StudyReader::context() const {
  auto context = std::make_unique<grpc::ClientContext>();
  context->set_deadline(std::chrono::system_clock::now() + timeout_);
  return context;
}

nlohmann::json StudyReader::studies(const std::string& filter, int page_size,
                                    const std::string& page_token) {
  v1::ListStudiesRequest request;
  request.set_filter(filter);
  request.set_page_size(page_size);
  request.set_page_token(page_token);
  v1::ListStudiesResponse reply;
  check(stub_->ListStudies(context().get(), request, &reply), "ListStudies");
  return to_json(reply);
}

v1::StudyRecord StudyReader::study_record(const std::string& id) {
  v1::GetStudyRequest request;
  request.set_id(id);
  v1::StudyRecord record;
  check(stub_->GetStudy(context().get(), request, &record), "GetStudy");
  return record;
}

nlohmann::json StudyReader::study(const std::string& id) {
  const v1::StudyRecord record = study_record(id);
  nlohmann::json runs = nlohmann::json::array();
  v1::ListRunsRequest list;
  list.set_study_id(id);
  list.set_page_size(kRunsPage);
  do {
    v1::ListRunsResponse page;
    check(stub_->ListRuns(context().get(), list, &page), "ListRuns");
    for (const v1::RunRecord& run : page.runs())
      runs.push_back(to_json(run));
    list.set_page_token(page.next_page_token());
  } while (!list.page_token().empty());
  return {{"study", to_json(record)}, {"runs", std::move(runs)}};
}

nlohmann::json StudyReader::results(const std::string& study_id) {
  v1::GetResultsRequest request;
  request.set_study_id(study_id);
  v1::GetResultsResponse reply;
  check(stub_->GetResults(context().get(), request, &reply), "GetResults");
  nlohmann::json out = to_json(reply);
  // Each result's details (wall time, solver statistics, run health) come as JSON text; they
  // are parsed here so a page reads them as values.
  for (nlohmann::json& result : out["results"]) {
    const std::string details = result.value("details_json", "");
    result["details"] = parse_or_null(details);
    result.erase("details_json");
  }
  return out;
}

nlohmann::json StudyReader::run(const std::string& id) {
  v1::GetRunRequest request;
  request.set_id(id);
  v1::RunRecord record;
  check(stub_->GetRun(context().get(), request, &record), "GetRun");
  return to_json(record);
}

nlohmann::json StudyReader::series(const std::string& run_id) {
  v1::GetSeriesRequest request;
  request.set_run_id(run_id);
  request.set_page_size(kSeriesPage);
  nlohmann::json rows = nlohmann::json::array();
  do {
    v1::GetSeriesResponse page;
    check(stub_->GetSeries(context().get(), request, &page), "GetSeries");
    for (const v1::MetricRow& row : page.rows())
      rows.push_back(to_json(row));
    request.set_page_token(page.next_page_token());
  } while (!request.page_token().empty());
  return {{"rows", std::move(rows)}};
}

nlohmann::json StudyReader::frame(const std::string& run_id, const FrameChoice& frame, int bins) {
  v1::QueryFrameRequest request;
  request.set_run_id(run_id);
  select(*request.mutable_frame(), frame);
  request.set_what("all");
  request.set_bins(bins);
  v1::QueryFrameResponse reply;
  check(stub_->QueryFrame(context().get(), request, &reply), "QueryFrame");
  nlohmann::json out = to_json(reply);
  out["analysis"] = parse_or_null(reply.analysis_json());
  out.erase("analysis_json");
  return out;
}

StudyReader::Picture StudyReader::picture(const std::string& run_id, const FrameChoice& frame,
                                          const std::string& colouring, bool hide_forces) {
  v1::GetPictureRequest request;
  request.set_run_id(run_id);
  select(*request.mutable_frame(), frame);
  request.set_colouring(colouring);
  request.set_hide_forces(hide_forces);
  v1::GetPictureResponse reply;
  check(stub_->GetPicture(context().get(), request, &reply), "GetPicture");
  return {reply.svg(), reply.frame_index(), reply.strain()};
}

}  // namespace granular::dashboard
