// One WatchStudy stream relayed to a browser as server-sent events: a thread reads the stream
// into a queue, and the HTTP handler takes events from it with a timeout, so it can write a
// keep-alive comment in between and notice a browser that went away (the write fails). Ending
// the relay cancels the gRPC call, which frees the reading thread at once.
#pragma once

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "dashboard/study_reader.hpp"

namespace granular::dashboard {

class WatchRelay {
 public:
  WatchRelay(StudyReader& reader, const std::string& study_id);
  ~WatchRelay();  // cancels the call and joins the thread
  WatchRelay(const WatchRelay&) = delete;
  WatchRelay& operator=(const WatchRelay&) = delete;

  struct Next {
    enum class Kind { Event, Idle, End } kind = Kind::Idle;
    // Event: the StudyEvent. End: "" after the study's last event, else {"error", "code"} (the
    // call failed, or ended before the study did).
    std::string json;
  };
  // The next event, Idle when none came within `wait`, End once the stream is over.
  Next next(std::chrono::milliseconds wait);

 private:
  void read_stream(StudyReader& reader, std::string study_id);

  grpc::ClientContext context_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<std::string> events_;
  bool ended_ = false;
  std::string end_json_;
  std::thread thread_;
};

}  // namespace granular::dashboard
