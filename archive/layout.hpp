// Internal: the names and shapes of the archive layout, shared by the writer and the reader so
// that the two cannot drift apart. docs/archive.md documents the same layout for users.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "protocol/simple_shear.hpp"

namespace granular::archive::layout {

// Root attribute: the layout version. A reader refuses other versions instead of misreading.
inline constexpr const char* kLayoutVersionAttr = "granular_archive_version";
inline constexpr std::int32_t kLayoutVersion = 1;
// Root attribute set by Writer::finish only.
inline constexpr const char* kCompleteAttr = "complete";

inline constexpr const char* kH5md = "/h5md";
inline constexpr const char* kParameters = "/parameters";
inline constexpr const char* kGrains = "/particles/grains";
inline constexpr const char* kBox = "/particles/grains/box";
inline constexpr const char* kContacts = "/contacts";
inline constexpr const char* kObservables = "/observables";
inline constexpr const char* kFrameObservables = "/observables/frames";
inline constexpr const char* kResults = "/results";

// The frames' step and time: one pair of datasets, hard-linked into every time-dependent group
// of the frames (H5MD allows the step and time of several elements to be shared this way).
inline constexpr const char* kFrameStep = "/particles/grains/box/edges/step";
inline constexpr const char* kFrameTime = "/particles/grains/box/edges/time";
inline constexpr const char* kBoxEdges = "/particles/grains/box/edges/value";
inline constexpr const char* kFrameOffset = "/contacts/frame_offset";

inline std::string grain_value(const std::string& name) {
  return std::string(kGrains) + "/" + name + "/value";
}
inline std::string frame_observable(const std::string& name) {
  return std::string(kFrameObservables) + "/" + name + "/value";
}
inline std::string contact_field(const std::string& name) {
  return std::string(kContacts) + "/" + name;
}

// Per-frame scalars of a Frame besides step and time, under /observables/frames/NAME/value.
inline const std::vector<std::string>& frame_scalars() {
  static const std::vector<std::string> names = {"strain", "period_origin", "period_length",
                                                 "bottom_level", "top_level"};
  return names;
}

// Per-grain, time-dependent elements under /particles/grains/NAME/value: [F, N] or [F, N, 2].
inline const std::vector<std::string>& grain_elements() {
  static const std::vector<std::string> names = {"position", "angle", "velocity",
                                                 "angular_velocity", "glued"};
  return names;
}

// Per-contact columns under /contacts/NAME, in the order of FrameContact.
inline const std::vector<std::string>& contact_fields() {
  static const std::vector<std::string> names = {"a",   "b",  "feature", "point", "normal",
                                                 "gap", "fn", "ft",      "branch"};
  return names;
}

// The series: column "step" and "time" are the shared /observables/strain/step and
// /observables/strain/time, hard-linked into /observables/NAME/ of every other column, whose
// values are /observables/NAME/value.
inline constexpr const char* kSeriesStep = "/observables/strain/step";
inline constexpr const char* kSeriesTime = "/observables/strain/time";
inline std::string series_value(const std::string& column) {
  return std::string(kObservables) + "/" + column + "/value";
}

// How a series column maps onto SeriesRow. Built from series_columns() so that a column added
// to the solver without a place here is refused loudly (ArchiveError) instead of dropped.
struct SeriesColumn {
  std::string name;
  std::string path;  // the dataset
  enum class Kind { Int64, Int32, Double } kind = Kind::Double;
  std::int64_t SeriesRow::*i64 = nullptr;
  int SeriesRow::*i32 = nullptr;
  double SeriesRow::*f64 = nullptr;
  // A column added after the first version of the layout: an archive written before it lacks
  // the dataset, reads NaN there, and gets the dataset (NaN for its earlier rows) when a writer
  // reopens it to append.
  bool added_later = false;
};
// Throws ArchiveError (naming the column) when series_columns() names a column unknown here.
const std::vector<SeriesColumn>& series_layout();

// Chunks: a frame's per-grain data are one chunk up to this size (a frame is read whole).
inline constexpr std::size_t kMaxFrameChunkBytes = std::size_t(1) << 20;
// Tables grow by appends that end inside a chunk, and that last chunk is compressed again at
// every append (the flush writes it). For the contacts, 64 KiB keeps that repeated work small
// next to a frame's 20 000 contacts (160 KiB a column) and leaves deflate enough data; 256 KiB
// chunks measured 30 % slower and 3 % larger.
inline constexpr std::size_t kContactChunkBytes = std::size_t(64) << 10;
// The series and the frame scalars get a row per output interval, a few hundred to a few
// thousand in a run: 8 KiB chunks (1 024 rows), since every append compresses the whole last
// chunk, filled or not, and a 64 KiB one made each tiny append cost about 10 ms.
inline constexpr std::size_t kSmallTableChunkBytes = std::size_t(8) << 10;

}  // namespace granular::archive::layout
