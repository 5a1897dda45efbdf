// The latest progress each worker reported for each run, kept in memory (not in the store:
// it changes every second and is worthless after a restart). WatchStudy reads it and waits on
// it for the next change.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "granular/v1/service.pb.h"

namespace granular::server {

class ProgressBoard {
 public:
  void update(const std::string& run_id, const v1::RunProgress& progress);
  void forget(const std::string& run_id);
  std::optional<v1::RunProgress> get(const std::string& run_id) const;
  // Every run on the board, by run id.
  std::vector<v1::RunProgress> all() const;
  // A counter bumped by every change (of the board or, through touch(), of the store).
  std::uint64_t version() const;
  void touch();
  // Waits until version() differs from `seen` or `timeout` passes; returns version().
  std::uint64_t wait_change(std::uint64_t seen, std::chrono::milliseconds timeout) const;

 private:
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  std::map<std::string, v1::RunProgress> progress_;
  std::uint64_t version_ = 0;
};

}  // namespace granular::server
