// A whole-archive check: every frame, the series and the results are read back and checked,
// as the server does before it stores an uploaded archive (a worker's file is not trusted to
// be what its name says) and as tools do before they rely on a file.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>

#include "archive/archive.hpp"

namespace granular::archive {

// What a verified archive holds.
struct ArchiveSummary {
  ArchiveHeader header;
  bool complete = false;
  std::size_t frames = 0, grains = 0, rows = 0;
  std::optional<SteadyState> steady;  // the results of a complete archive
};

// Throws ArchiveError naming the first problem:
//  - everything Reader::open refuses (not HDF5, another layout, damaged tables);
//  - a header whose params_hash is not 64 lowercase hex digits, or whose particle count is not
//    positive;
//  - a frame that Frame::validate refuses, whose grain count is not the header's particle
//    count, or whose step is below the previous frame's;
//  - a series row whose step is below the previous row's;
//  - a complete archive without its results (steady state, compression, result JSON).
ArchiveSummary verify(const std::filesystem::path& path);

}  // namespace granular::archive
