// `granular-worker demo`: a built-in engine scene run end to end, with a JSON summary.
#pragma once

#include <CLI/CLI.hpp>

namespace granular {

void register_demo_command(CLI::App& app);

}  // namespace granular
