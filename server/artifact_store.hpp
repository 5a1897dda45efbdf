// The files workers upload (run archives, checkpoints), kept under DATA/artifacts/RUN/KIND.
//
// An upload is written to a temporary file beside its final place, checked against the size
// and SHA-256 its header announced, flushed to disk, and only then renamed over the previous
// version and recorded in the store: a crash at any point leaves either the old artifact or
// the new one, never half a file.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <string_view>

#include "study/sha256.hpp"

namespace granular::server {

class ArtifactStore {
 public:
  explicit ArtifactStore(std::filesystem::path root);

  // Kinds a worker may send; anything else is refused (the name becomes a path).
  static bool known_kind(std::string_view kind);
  std::filesystem::path path_of(const std::string& run_id, const std::string& kind) const;

  // One upload in progress.
  class Upload {
   public:
    Upload(std::filesystem::path final_path, std::int64_t size, std::string sha256);
    ~Upload();  // an upload not committed leaves nothing behind
    // Throws std::invalid_argument when more bytes arrive than announced.
    void write(std::string_view bytes);
    // Checks size and digest (std::invalid_argument naming the mismatch) and flushes the file
    // to disk; the previous version is still in place.
    void seal();
    // The file the bytes were written to, to check its content between seal and commit.
    const std::filesystem::path& staged_path() const { return temp_; }
    // Moves the file into place, sealing it first if need be. Returns the final path.
    std::filesystem::path commit();

   private:
    std::filesystem::path final_, temp_;
    std::int64_t size_ = 0, written_ = 0;
    std::string sha256_;
    std::ofstream out_;
    Sha256 hash_;
    bool sealed_ = false, committed_ = false;
  };

  std::unique_ptr<Upload> begin(const std::string& run_id, const std::string& kind,
                                std::int64_t size, const std::string& sha256) const;

 private:
  std::filesystem::path root_;
};

}  // namespace granular::server
