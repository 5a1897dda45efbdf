#include "server/progress_board.hpp"

namespace granular::server {

void ProgressBoard::update(const std::string& run_id, const v1::RunProgress& progress) {
  std::lock_guard lock(mutex_);
  progress_[run_id] = progress;
  ++version_;
  changed_.notify_all();
}

void ProgressBoard::forget(const std::string& run_id) {
  std::lock_guard lock(mutex_);
  progress_.erase(run_id);
  ++version_;
  changed_.notify_all();
}

std::vector<v1::RunProgress> ProgressBoard::all() const {
  std::lock_guard lock(mutex_);
  std::vector<v1::RunProgress> out;
  out.reserve(progress_.size());
  for (const auto& [id, p] : progress_)
    out.push_back(p);
  return out;
}

std::optional<v1::RunProgress> ProgressBoard::get(const std::string& run_id) const {
  std::lock_guard lock(mutex_);
  auto it = progress_.find(run_id);
  if (it == progress_.end()) return std::nullopt;
  return it->second;
}

std::uint64_t ProgressBoard::version() const {
  std::lock_guard lock(mutex_);
  return version_;
}

void ProgressBoard::touch() {
  std::lock_guard lock(mutex_);
  ++version_;
  changed_.notify_all();
}

std::uint64_t ProgressBoard::wait_change(std::uint64_t seen,
                                         std::chrono::milliseconds timeout) const {
  std::unique_lock lock(mutex_);
  changed_.wait_for(lock, timeout, [&] { return version_ != seen; });
  return version_;
}

}  // namespace granular::server
