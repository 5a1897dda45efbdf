// The HDF5 archive of one run: header (study and run parameters), frames (grains, walls,
// period, contacts), the time series and the results. This library is the one place that
// knows the file layout; docs/archive.md describes it for readers using h5py or h5dump.
//
// The layout is H5MD-style (https://www.nongnu.org/h5md/): /h5md, /parameters,
// /particles/grains, /contacts, /observables, /results, and a root attribute `complete` that
// only Writer::finish sets, so a reader can tell an archive whose writer stopped early.
//
// Every function throws ArchiveError (a std::runtime_error) naming the file, the object and
// the reason HDF5 gave. The HDF5 library of Debian's serial build is not thread-safe, so all
// calls into it from this library are serialised by one process-wide lock: Readers and Writers
// may be used from several threads (each object from one thread at a time).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "analysis/frame.hpp"
#include "protocol/run_results.hpp"

namespace granular::archive {

class ArchiveError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Written once, when the archive is created.
struct ArchiveHeader {
  std::string software_version;  // the project version that wrote the archive
  std::string study_json;        // the study message in protobuf's JSON form
  std::string run_name;
  std::string params_hash;  // canonical hash of the run parameters (study/study_runs.hpp)
  std::string params_text;  // the canonical text that was hashed
  int particles = 0;
  double size_span = 0.0;
  std::uint64_t seed = 0;
  std::string shape_case;  // "A", "B" or "CUSTOM"
};

class Writer {
 public:
  // Creates the archive, replacing any file at `path` (a run that starts over starts a new
  // archive; a resumed run uses open_append). The folder must exist.
  static Writer create(const std::filesystem::path& path, const ArchiveHeader& header);
  // Opens an archive to continue it (a resumed run). Clears `complete` and /results: they
  // describe a finished run, and the resumed one writes them again when it finishes. Frames or
  // series rows left half-written by a writer that was killed are dropped.
  static Writer open_append(const std::filesystem::path& path);

  Writer(Writer&& other) noexcept;
  Writer& operator=(Writer&& other) noexcept;
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;
  // Closes the file without marking it complete; errors are logged, not thrown.
  ~Writer();

  // Drops the frames and series rows whose step is greater than `step` (the archive of a run
  // resumed from the checkpoint at `step` then continues without duplicates).
  void truncate_after(std::int64_t step);

  // The first frame fixes the grain count and the static data (diameter, lambda); later frames
  // must match them bit for bit. Steps must not decrease. The frame is validated first
  // (Frame::validate); anything refused is named in the ArchiveError and nothing is written.
  void append_frame(const Frame& frame);
  // Steps must not decrease.
  void append_series(const SeriesRow& row);
  void append_series(std::span<const SeriesRow> rows);
  // Replaces any results written before.
  void write_results(const SteadyState& steady, const CompressionReport& compression,
                     const std::string& result_json);
  // Marks the archive complete, flushes and closes it. The writer cannot be used afterwards.
  void finish();

  std::size_t frame_count() const;
  std::size_t series_count() const;
  const std::filesystem::path& path() const;

 private:
  struct Impl;
  explicit Writer(std::unique_ptr<Impl> impl);
  Impl& impl() const;
  std::unique_ptr<Impl> impl_;
};

class Reader {
 public:
  // Throws ArchiveError when the file is missing, is not HDF5, or is not a granular archive
  // of a layout version this library reads.
  static Reader open(const std::filesystem::path& path);

  Reader(Reader&& other) noexcept;
  Reader& operator=(Reader&& other) noexcept;
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;
  ~Reader();

  const ArchiveHeader& header() const;
  // Whether the writer finished (Writer::finish). A partial archive is still readable.
  bool complete() const;

  std::size_t frame_count() const;
  std::size_t grain_count() const;  // 0 before the first frame
  // Frame metadata without reading the grains. k < frame_count(), or ArchiveError.
  std::int64_t frame_step(std::size_t k) const;
  double frame_time(std::size_t k) const;
  double frame_strain(std::size_t k) const;
  // Exactly the frame that was written, doubles bit for bit.
  Frame frame(std::size_t k) const;
  // The index of the frame whose strain is nearest to `strain` (the first on a tie).
  std::size_t frame_at_strain(double strain) const;
  Frame last_frame() const;

  std::vector<SeriesRow> series() const;

  std::optional<std::string> result_json() const;
  std::optional<SteadyState> steady_state() const;
  std::optional<CompressionReport> compression() const;

  const std::filesystem::path& path() const;

 private:
  struct Impl;
  explicit Reader(std::unique_ptr<Impl> impl);
  Impl& impl() const;
  std::unique_ptr<Impl> impl_;
};

}  // namespace granular::archive
