#include "archive/verify.hpp"

#include <algorithm>
#include <string>

namespace granular::archive {

namespace {

bool is_hex_digest(const std::string& s) {
  if (s.size() != 64) return false;
  for (char c : s)
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  return true;
}

// A text from the file, quoted when it is printable ASCII of modest length, else described:
// a refusal must not carry the file's arbitrary bytes on.
std::string printable(const std::string& s) {
  const bool plain = s.size() <= 128 &&
                     std::all_of(s.begin(), s.end(), [](char c) { return c >= 0x20 && c < 0x7f; });
  if (!plain)
    return std::string("(").append(std::to_string(s.size())).append(" bytes, not plain text)");
  std::string quoted(1, '"');
  quoted.append(s).push_back('"');
  return quoted;
}

}  // namespace

ArchiveSummary verify(const std::filesystem::path& path) {
  const Reader r = Reader::open(path);
  const std::string name = path.string();
  auto refuse = [&](const std::string& why) { throw ArchiveError(name + ": " + why); };
  ArchiveSummary s;
  s.header = r.header();
  s.complete = r.complete();
  s.frames = r.frame_count();
  s.grains = r.grain_count();
  if (!is_hex_digest(s.header.params_hash))
    refuse("params_hash " + printable(s.header.params_hash) + " is not 64 lowercase hex digits");
  if (s.header.particles <= 0)
    refuse("the header's particle count is " + std::to_string(s.header.particles));
  if (s.frames > 0 && s.grains != static_cast<std::size_t>(s.header.particles))
    refuse("the frames hold " + std::to_string(s.grains) + " grains, the header says " +
           std::to_string(s.header.particles));
  std::int64_t last_step = 0;
  for (std::size_t k = 0; k < s.frames; ++k) {
    (void)r.frame(k);  // validated by the reader
    const std::int64_t step = r.frame_step(k);
    if (k > 0 && step < last_step)
      refuse("frame " + std::to_string(k) + " is at step " + std::to_string(step) +
             ", before the previous frame's " + std::to_string(last_step));
    last_step = step;
  }
  const std::vector<SeriesRow> rows = r.series();
  s.rows = rows.size();
  for (std::size_t k = 1; k < rows.size(); ++k)
    if (rows[k].step < rows[k - 1].step)
      refuse("series row " + std::to_string(k) + " is at step " + std::to_string(rows[k].step) +
             ", before the previous row's " + std::to_string(rows[k - 1].step));
  if (s.complete) {
    s.steady = r.steady_state();
    if (!s.steady) refuse("complete, but without /results/steady_state");
    if (!r.compression()) refuse("complete, but without /results/compression");
    if (!r.result_json()) refuse("complete, but without /results/result_json");
  }
  return s;
}

}  // namespace granular::archive
