// Microstructure and pictures of archived frames: the server opens a run's HDF5 archive, picks
// the frame the request names and runs the analysis library (analysis/frame_analysis.hpp) or the
// picture writer (picture/frame_picture.hpp) on it.
#pragma once

#include <filesystem>

#include "db/store.hpp"
#include "granular/v1/service.pb.h"
#include "server/artifact_store.hpp"

namespace granular::server {

// The archive file of a run (of the run it reused its result from, if so). Throws
// db::NotFound when the run has none yet.
std::filesystem::path archive_of(db::Store& store, const ArtifactStore& artifacts,
                                 const db::RunRecord& run);

// std::invalid_argument (naming the field) for a bad selector, `what`, bins or class width.
v1::QueryFrameResponse query_frame(const std::filesystem::path& archive,
                                   const v1::QueryFrameRequest& request);
v1::GetPictureResponse picture(const std::filesystem::path& archive,
                               const v1::GetPictureRequest& request);

}  // namespace granular::server
