// A fixed team of threads that run one function together and meet at barriers.
//
// Built for the partitioned NLGS (nlgs_partitioned.hpp): a solve is thousands of sweeps with two
// or three meeting points each, so a meeting must cost a few hundred nanoseconds, not the tens
// of microseconds of a condition variable. Threads spin at a barrier (with a pause instruction,
// then yielding if the wait grows long, so an oversubscribed machine still makes progress) and
// sleep on a condition variable between two runs, where the caller's serial work (detection,
// output) can take milliseconds.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace granular {

class ThreadTeam {
 public:
  // A team of `size` threads: the caller plus size - 1 helpers. Throws std::invalid_argument
  // for size < 1.
  explicit ThreadTeam(int size);
  ~ThreadTeam();
  ThreadTeam(const ThreadTeam&) = delete;
  ThreadTeam& operator=(const ThreadTeam&) = delete;

  int size() const { return size_; }

  // Runs job(index) on every member (the caller is index 0) and returns when all are done.
  // The job may call barrier(); every member must call it the same number of times, so a job
  // that meets at barriers must not throw between them. An exception thrown by a job is
  // rethrown here (the first one, by member index).
  void run(const std::function<void(int)>& job);

  // Inside a job: waits until every member has arrived.
  void barrier();

 private:
  void helper_loop(int index);

  int size_;
  std::vector<std::thread> helpers_;

  // Start/finish of a run.
  std::mutex mutex_;
  std::condition_variable wake_;
  const std::function<void(int)>* job_ = nullptr;
  std::uint64_t run_generation_ = 0;
  bool quit_ = false;
  std::atomic<int> running_{0};
  std::vector<std::exception_ptr> errors_;

  // The spinning barrier: members count in; the last one resets the count and moves the
  // generation on, which releases the others.
  alignas(64) std::atomic<int> arrived_{0};
  alignas(64) std::atomic<std::uint32_t> barrier_generation_{0};
};

}  // namespace granular
