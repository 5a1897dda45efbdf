// `granular-worker serve --server HOST:PORT --slots N`: leases runs from a granular-server and
// runs them, N at a time, until stopped (SIGINT/SIGTERM: running runs are checkpointed and
// handed back) or, with --exit-when-idle, once nothing has been queued for that long.
#pragma once

#include <CLI/CLI.hpp>

namespace granular {

void register_serve_command(CLI::App& app);

}  // namespace granular
