// SHA-256 as hex, from OpenSSL (libssl-dev): the canonical run hash (study/study_runs.hpp) and
// the checksums of artifacts moving between workers and the server.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <string_view>

namespace granular {

// The SHA-256 digest of `bytes` as 64 lowercase hex digits.
std::string sha256_hex(std::string_view bytes);

// A digest fed in pieces (an artifact arriving in chunks).
class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(Sha256&&) noexcept;
  Sha256& operator=(Sha256&&) noexcept;
  void update(std::string_view bytes);
  // The digest of everything fed so far, as hex; the object is spent afterwards.
  std::string finish();

 private:
  struct Context;
  std::unique_ptr<Context> context_;
};

// The digest of a file's content. Throws std::runtime_error naming the path if unreadable.
std::string sha256_file(const std::filesystem::path& path);

}  // namespace granular
