// What the server accepts as a run's artifact (UploadArtifact) and as the archive behind a
// result (CompleteRun). The bytes' size and SHA-256 prove only that they arrived as sent; a
// worker may still send random bytes, another run's archive or a checkpoint of other
// parameters, which frame queries and resumed runs would then trust. So before an upload
// replaces the stored file:
//  - an archive must pass archive::verify, in a child process (server/archive_verifier.hpp:
//    every frame, the series and the results read back and checked), and carry this run's
//    parameters (hash, canonical text, particles, seed, size span, case);
//  - a checkpoint must be a shear checkpoint made for this run's parameters (its header; the
//    worker that resumes from it loads the rest, and starts afresh if it cannot).
// And a result is accepted only from a run whose stored archive is complete and holds the same
// steady state, bit for bit. That proves consistency, not honesty: both come from the worker
// that holds the lease, which is why only a worker token may send either.
#pragma once

#include <filesystem>
#include <string>

#include "db/types.hpp"
#include "granular/v1/service.pb.h"
#include "server/archive_verifier.hpp"

namespace granular::server {

// Throws StudyError with field "archive" or "checkpoint" naming what is wrong. An archive is
// read through `verify` (server/archive_verifier.hpp).
void check_artifact(const std::filesystem::path& file, const std::string& kind,
                    const db::RunRecord& run, const ArchiveVerifier& verify);

// Throws StudyError (field "archive" when the archive is missing, incomplete or unreadable;
// the result's field when a value differs from the archive's).
void check_result_against_archive(const v1::RunResult& result,
                                  const std::filesystem::path& archive_file);

}  // namespace granular::server
