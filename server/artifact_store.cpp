#include "server/artifact_store.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <random>
#include <stdexcept>

namespace granular::server {

namespace fs = std::filesystem;

namespace {

// fsync by path: std::ofstream offers no way to reach the descriptor.
void sync_file(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) throw std::runtime_error("cannot open " + path.string() + " to sync it");
  const int rc = ::fsync(fd);
  ::close(fd);
  if (rc != 0) throw std::runtime_error("fsync failed for " + path.string());
}

bool is_run_id(const std::string& id) {
  if (id.size() < 5 || id.size() > 64) return false;
  for (char c : id)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-')) return false;
  return true;
}

}  // namespace

ArtifactStore::ArtifactStore(fs::path root) : root_(std::move(root)) {
  fs::create_directories(root_);
}

bool ArtifactStore::known_kind(std::string_view kind) {
  return kind == "archive" || kind == "checkpoint";
}

fs::path ArtifactStore::path_of(const std::string& run_id, const std::string& kind) const {
  if (!is_run_id(run_id)) throw std::invalid_argument("not a run id: \"" + run_id + "\"");
  if (!known_kind(kind)) throw std::invalid_argument("unknown artifact kind \"" + kind + "\"");
  return root_ / run_id / (kind == "archive" ? "archive.h5" : "checkpoint");
}

std::unique_ptr<ArtifactStore::Upload> ArtifactStore::begin(const std::string& run_id,
                                                            const std::string& kind,
                                                            std::int64_t size,
                                                            const std::string& sha256) const {
  if (size < 0) throw std::invalid_argument("artifact size " + std::to_string(size));
  if (sha256.size() != 64) throw std::invalid_argument("sha256 \"" + sha256 + "\" is not 64 hex");
  const fs::path final_path = path_of(run_id, kind);
  fs::create_directories(final_path.parent_path());
  return std::make_unique<Upload>(final_path, size, sha256);
}

ArtifactStore::Upload::Upload(fs::path final_path, std::int64_t size, std::string sha256)
    : final_(std::move(final_path)), size_(size), sha256_(std::move(sha256)) {
  std::random_device rd;
  temp_ = final_.string() + ".upload-" + std::to_string(rd());
  out_.open(temp_, std::ios::binary | std::ios::trunc);
  if (!out_) throw std::runtime_error("cannot write " + temp_.string());
}

ArtifactStore::Upload::~Upload() {
  if (committed_) return;
  out_.close();
  std::error_code ignored;
  fs::remove(temp_, ignored);
}

void ArtifactStore::Upload::write(std::string_view bytes) {
  written_ += std::int64_t(bytes.size());
  if (written_ > size_)
    throw std::invalid_argument("more than the announced " + std::to_string(size_) + " bytes");
  out_.write(bytes.data(), std::streamsize(bytes.size()));
  if (!out_) throw std::runtime_error("write failed: " + temp_.string());
  hash_.update(bytes);
}

void ArtifactStore::Upload::seal() {
  if (sealed_) return;
  if (written_ != size_)
    throw std::invalid_argument("received " + std::to_string(written_) +
                                " bytes of the announced " + std::to_string(size_));
  const std::string digest = hash_.finish();
  if (digest != sha256_)
    throw std::invalid_argument("sha256 of the received bytes is " + digest + ", announced " +
                                sha256_);
  out_.close();
  if (!out_) throw std::runtime_error("close failed: " + temp_.string());
  sync_file(temp_);
  sealed_ = true;
}

fs::path ArtifactStore::Upload::commit() {
  seal();
  fs::rename(temp_, final_);
  committed_ = true;
  return final_;
}

}  // namespace granular::server
