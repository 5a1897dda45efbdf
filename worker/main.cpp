// granular-worker: runs the contact-dynamics engine. Sub-commands are registered by their own
// files: `run` runs a study without a server, `serve` runs the runs a granular-server hands
// out, `analyze` computes the microstructure of a run's stored state, `export` writes a run
// archive as VTK files for ParaView, `demo` runs the engine's built-in box scene.
#include <spdlog/cfg/env.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>

#include "worker/analyze_command.hpp"
#include "worker/demo_command.hpp"
#include "worker/export_command.hpp"
#include "worker/run_command.hpp"
#include "worker/serve_command.hpp"

int main(int argc, char** argv) {
  // Logs go to stderr so stdout stays machine-readable; SPDLOG_LEVEL=debug for more.
  spdlog::set_default_logger(spdlog::stderr_color_mt("granular"));
  spdlog::cfg::load_env_levels();
  CLI::App app{"granular-worker: contact-dynamics engine runner"};
  app.require_subcommand(1);
  granular::register_analyze_command(app);
  granular::register_demo_command(app);
  granular::register_export_command(app);
  granular::register_run_command(app);
  granular::register_serve_command(app);
  try {
    CLI11_PARSE(app, argc, argv);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
  return 0;
}
