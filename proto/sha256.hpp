// SHA-256 of a byte string as hex, for the canonical run hash (proto/study_runs.hpp), from
// OpenSSL (libssl-dev).
#pragma once

#include <string>
#include <string_view>

namespace granular {

// The SHA-256 digest of `bytes` as 64 lowercase hex digits.
std::string sha256_hex(std::string_view bytes);

}  // namespace granular
