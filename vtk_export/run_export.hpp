// A run archive (archive/archive.hpp) as a ParaView time series (docs/paraview.md).
//
// OUT/run.pvd indexes one multiblock file per frame (OUT/frames/NNNNNN.vtm: blocks grains,
// centres, contacts, walls); OUT/grains.pvd, centres.pvd, contacts.pvd and walls.pvd index
// each kind alone, for a pipeline on one of them (a Tube filter on the contacts). NNNNNN is
// the frame's index in the archive. The time value of a frame is its shear strain (or its time,
// TimeAxis::Time). A frame at the step of a frame already exported is left out (an
// archive written before the writers kept one frame per step can hold the compressed sample
// twice), so that no index has two entries at one time.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "vtk_export/frame_vtk.hpp"
#include "vtk_export/vtk_xml.hpp"

namespace granular::vtk {

enum class TimeAxis { Strain, Time };

// The frames named by `spec`, in the order named, each once (where first named), of an archive
// of `count` frames: "all", or a comma-separated list of indices (0-based), ranges "A-B" (both
// included), "last" (the last frame) and "every:K" (every K-th frame from the first, and the
// last). Throws std::invalid_argument naming the bad item and the archive's range.
std::vector<std::size_t> parse_frame_selection(const std::string& spec, std::size_t count);

struct ExportOptions {
  std::string frames = "all";  // parse_frame_selection
  Encoding encoding = Encoding::Binary;
  TimeAxis time = TimeAxis::Strain;
  int arc_segments = 12;
  double class_width = 1.0;  // shape classes (analysis/shape_classes.hpp)
  double class_top = 0.0;    // 0: the largest lambda of the run
  double force_threshold = 0.0;
};

struct ExportedFrame {
  std::size_t index = 0;  // in the archive
  std::int64_t step = 0;
  double strain = 0.0, time = 0.0;
  std::size_t grains = 0, contacts = 0;
  std::uintmax_t bytes = 0;  // of its files together
};

struct ExportReport {
  std::filesystem::path run_pvd;  // OUT/run.pvd
  std::vector<ExportedFrame> frames;
  // Selected frames left out: at the same step as the frame exported before them.
  std::vector<std::size_t> skipped;
  std::uintmax_t bytes = 0;  // every file written
};

// Called after each frame with the frames done and the frames to do.
using ExportProgress =
    std::function<void(const ExportedFrame& frame, std::size_t done, std::size_t total)>;

// Writes the selected frames of the archive at `archive_path` into `out_dir` (created if
// missing). The indexes of an earlier export into `out_dir` are removed before the first frame
// is written and the new ones written after the last, so an export that fails midway leaves no
// index, and the new indexes name only this export's files. Throws std::invalid_argument for a bad
// option or frame selection and std::runtime_error (archive::ArchiveError for the archive) naming
// the file for a missing or unreadable archive, an archive without frames, or a file that cannot be
// written.
ExportReport export_run(const std::filesystem::path& archive_path,
                        const std::filesystem::path& out_dir, const ExportOptions& options,
                        const ExportProgress& progress = {});

}  // namespace granular::vtk
