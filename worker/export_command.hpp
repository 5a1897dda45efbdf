// `granular-worker export --vtk OUT RUN.h5`: a run archive as VTK XML files with a ParaView
// time index (vtk_export/run_export.hpp, docs/paraview.md).
#pragma once

#include <CLI/CLI.hpp>

namespace granular {

void register_export_command(CLI::App& app);

}  // namespace granular
