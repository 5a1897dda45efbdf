// `granular-worker run STUDY.json --out DIR`: every run of a study, one after the other,
// without a server. Time series as CSV in DIR, a JSON summary of the steady states on stdout,
// progress on stderr. A run interrupted (killed, or stopped with Ctrl-C) resumes from its last
// checkpoint in DIR when the same command is run again.
#pragma once

#include <CLI/CLI.hpp>

namespace granular {

void register_run_command(CLI::App& app);

}  // namespace granular
