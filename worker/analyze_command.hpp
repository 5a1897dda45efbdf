// `granular-worker analyze RUN... --study STUDY.json`: the microstructure of stored runs
// (docs/analysis.md). RUN is a state file that `granular-worker run` writes in its --out folder
// (<name>.final at the end of a run, <name>.checkpoint while it runs), or that path without its
// extension (the final state is then preferred). JSON on stdout; with --csv the distributions,
// classes and scalars as CSV; with --svg pictures of the sample with its force network and polar
// plots of the distributions.
#pragma once

#include <CLI/CLI.hpp>

namespace granular {

void register_analyze_command(CLI::App& app);

}  // namespace granular
