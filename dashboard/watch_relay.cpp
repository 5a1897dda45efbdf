#include "dashboard/watch_relay.hpp"

#include <nlohmann/json.hpp>

#include "access/status_names.hpp"
#include "dashboard/proto_json.hpp"

namespace granular::dashboard {

namespace {
// Events a slow browser may fall behind by; older ones are dropped (each event holds every
// run's progress, so the newest says all).
constexpr std::size_t kMaxQueued = 64;
}  // namespace

WatchRelay::WatchRelay(StudyReader& reader, const std::string& study_id)
    : thread_([this, &reader, study_id] { read_stream(reader, study_id); }) {}

WatchRelay::~WatchRelay() {
  context_.TryCancel();
  thread_.join();
}

void WatchRelay::read_stream(StudyReader& reader, std::string study_id) {
  std::string error;
  bool final_seen = false;
  try {
    v1::WatchStudyRequest request;
    request.set_id(study_id);
    auto stream = reader.stub().WatchStudy(&context_, request);
    v1::StudyEvent event;
    while (stream->Read(&event)) {
      final_seen = event.final();
      std::string text =
          to_json(event).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
      std::lock_guard lock(mutex_);
      events_.push_back(std::move(text));
      if (events_.size() > kMaxQueued) events_.pop_front();
      changed_.notify_all();
    }
    const grpc::Status status = stream->Finish();
    // A stream that ends before the study's last event did not end well, whatever its status
    // says (CANCELLED: the relay itself is closing, and nobody reads the end).
    if (!status.ok() && status.error_code() != grpc::StatusCode::CANCELLED)
      error = nlohmann::json{{"error", "WatchStudy: " + status.error_message()},
                             {"code", access::status_code_name(status.error_code())}}
                  .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    else if (!final_seen)
      error = nlohmann::json{{"error", "WatchStudy ended before the study did"},
                             {"code", access::status_code_name(status.error_code())}}
                  .dump();
  } catch (const std::exception& e) {
    error = nlohmann::json{{"error", std::string("WatchStudy: ") + e.what()}, {"code", "INTERNAL"}}
                .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  }
  std::lock_guard lock(mutex_);
  ended_ = true;
  end_json_ = std::move(error);
  changed_.notify_all();
}

WatchRelay::Next WatchRelay::next(std::chrono::milliseconds wait) {
  std::unique_lock lock(mutex_);
  changed_.wait_for(lock, wait, [this] { return !events_.empty() || ended_; });
  if (!events_.empty()) {
    Next out{Next::Kind::Event, std::move(events_.front())};
    events_.pop_front();
    return out;
  }
  if (ended_) return {Next::Kind::End, end_json_};
  return {Next::Kind::Idle, {}};
}

}  // namespace granular::dashboard
