// How the server verifies an uploaded run archive (archive/verify.hpp) before it keeps it.
//
// HDF5 is a large C library, and Debian 12's HDF5 1.10 has memory-safety faults on some damaged
// files: an archive with four bytes changed made it write 256 KiB past a heap buffer
// (H5HG_read, reading a variable-length string), found by fuzz/archive_reader_fuzz under
// AddressSanitizer within a minute. A file that makes the library crash, hang or swell must not
// take the server down, so granular-server reads an upload in a child process of its own
// program (`granular-server --verify-archive FILE SECONDS`) with bounded memory and time: the
// child prints the archive's summary; a refusal or a crash refuses the upload, and a check out
// of time asks the worker to send it again (a file that always hangs the library is then
// retried until the run's attempts are spent). What this cannot catch is a fault that corrupts
// memory silently (that overflow does not crash a release build): the server reads stored archives
// in its own process later (frame queries, results), so only holders of a worker token may upload.
#pragma once

#include <chrono>
#include <filesystem>
#include <functional>

#include "archive/verify.hpp"

namespace granular::server {

// Returns the summary or throws archive::ArchiveError naming why the file is refused.
using ArchiveVerifier = std::function<archive::ArchiveSummary(const std::filesystem::path&)>;

// archive::verify in the caller's process (tests, tools that trust their files).
ArchiveVerifier in_process_verifier();

// `program --verify-archive FILE SECONDS` in a child process, which gets `timeout` of CPU and
// wall time and 2 GiB of address space; at most `concurrent` children run at once, and a call
// waits at most `slot_wait` for its turn. The summary comes back without the steady state. A
// child that runs out of time, a turn not come, or a child that cannot be started throw
// Unavailable (rpc_status.hpp: the worker sends the file again later); a child that crashes
// refuses the file. The server keeps timeout + slot_wait within its lease (server/main.cpp), so
// a worker's lease outlasts the check of its upload.
ArchiveVerifier child_process_verifier(std::filesystem::path program,
                                       std::chrono::seconds timeout = std::chrono::seconds(15),
                                       int concurrent = 2,
                                       std::chrono::seconds slot_wait = std::chrono::seconds(7));

// The child's side, called by granular-server's main for `--verify-archive FILE`: verifies the
// file, prints its summary (or the refusal) as one JSON object on stdout; returns the exit
// status, 0 when the archive verified and 1 when it was refused.
int verify_archive_main(const std::filesystem::path& file, std::chrono::seconds limit);

}  // namespace granular::server
