// Wall-clock time as the store takes it (unix milliseconds).
#pragma once

#include <chrono>
#include <cstdint>

namespace granular::server {

inline std::int64_t now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace granular::server
