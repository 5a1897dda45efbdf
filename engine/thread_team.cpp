#include "engine/thread_team.hpp"

#include <stdexcept>
#include <string>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace granular {

namespace {

inline void cpu_pause() {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

// Spins before yielding: long enough to cover the imbalance of one sweep phase on a quiet
// machine (tens of microseconds), short enough that a descheduled partner gets its core back.
// Tried and not kept: sleeping in the futex (std::atomic::wait) after 4 096 spins instead of
// yielding. It was slower quiet (1 000 grains, 2 threads: 1.09x one thread against 1.17x) and
// slower beside a CPU-bound process (0.17x against 0.36x): the wake-ups cost more than the
// spinning (docs/performance.md, "Shared cores").
constexpr int kSpinsBeforeYield = 1 << 14;

}  // namespace

ThreadTeam::ThreadTeam(int size) : size_(size), errors_(static_cast<std::size_t>(size)) {
  if (size < 1)
    throw std::invalid_argument("thread team size " + std::to_string(size) + " must be >= 1");
  helpers_.reserve(static_cast<std::size_t>(size - 1));
  for (int i = 1; i < size; ++i)
    helpers_.emplace_back([this, i] { helper_loop(i); });
}

ThreadTeam::~ThreadTeam() {
  {
    std::lock_guard lock(mutex_);
    quit_ = true;
  }
  wake_.notify_all();
  for (std::thread& t : helpers_)
    t.join();
}

void ThreadTeam::helper_loop(int index) {
  std::uint64_t seen = 0;
  for (;;) {
    const std::function<void(int)>* job = nullptr;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return quit_ || run_generation_ != seen; });
      if (quit_) return;
      seen = run_generation_;
      job = job_;
    }
    try {
      (*job)(index);
    } catch (...) {
      errors_[static_cast<std::size_t>(index)] = std::current_exception();
    }
    if (running_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
      std::lock_guard lock(mutex_);
      wake_.notify_all();
    }
  }
}

void ThreadTeam::run(const std::function<void(int)>& job) {
  for (std::exception_ptr& e : errors_)
    e = nullptr;
  if (size_ > 1) {
    running_.store(size_ - 1, std::memory_order_release);
    {
      std::lock_guard lock(mutex_);
      job_ = &job;
      ++run_generation_;
    }
    wake_.notify_all();
  }
  try {
    job(0);
  } catch (...) {
    errors_[0] = std::current_exception();
  }
  if (size_ > 1) {
    // The helpers finish within a sweep phase of the caller: spin first, then sleep.
    for (int spin = 0; running_.load(std::memory_order_acquire) != 0; ++spin) {
      if (spin < kSpinsBeforeYield) {
        cpu_pause();
        continue;
      }
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return running_.load(std::memory_order_acquire) == 0; });
    }
  }
  for (std::exception_ptr& e : errors_)
    if (e) std::rethrow_exception(e);
}

void ThreadTeam::barrier() {
  if (size_ == 1) return;
  const std::uint32_t generation = barrier_generation_.load(std::memory_order_acquire);
  if (arrived_.fetch_add(1, std::memory_order_acq_rel) == size_ - 1) {
    arrived_.store(0, std::memory_order_relaxed);
    barrier_generation_.store(generation + 1, std::memory_order_release);
    return;
  }
  for (int spin = 0; barrier_generation_.load(std::memory_order_acquire) == generation; ++spin) {
    if (spin < kSpinsBeforeYield)
      cpu_pause();
    else
      std::this_thread::yield();
  }
}

}  // namespace granular
