#include "worker/export_command.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "vtk_export/run_export.hpp"

namespace granular {

namespace {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

struct ExportArgs {
  std::string archive;
  std::string vtk;
  std::string time = "strain";
  bool ascii = false;
  vtk::ExportOptions options;
};

int export_archive(ExportArgs& a) {
  vtk::ExportOptions o = a.options;
  o.encoding = a.ascii ? vtk::Encoding::Ascii : vtk::Encoding::Binary;
  o.time = a.time == "time" ? vtk::TimeAxis::Time : vtk::TimeAxis::Strain;
  const Clock::time_point start = Clock::now();
  Clock::time_point last = start;
  // One line every few seconds, and the last frame: a short export says nothing until its end,
  // a long one shows it is moving.
  const auto progress = [&](const vtk::ExportedFrame& f, std::size_t done, std::size_t total) {
    const Clock::time_point now = Clock::now();
    if (now - last < std::chrono::seconds(2) && done < total) return;
    last = now;
    spdlog::info("export: frame {} ({}/{}), strain {:.4f}: {} grains, {} contacts", f.index, done,
                 total, f.strain, f.grains, f.contacts);
  };
  const vtk::ExportReport r = vtk::export_run(a.archive, a.vtk, o, progress);
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  spdlog::info("export: {} frames, {:.1f} MiB in {:.2f} s; open {} in ParaView", r.frames.size(),
               double(r.bytes) / (1024.0 * 1024.0), seconds, r.run_pvd.string());
  json frames = json::array();
  for (const vtk::ExportedFrame& f : r.frames)
    frames.push_back({{"index", f.index},
                      {"step", f.step},
                      {"strain", f.strain},
                      {"time", f.time},
                      {"grains", f.grains},
                      {"contacts", f.contacts},
                      {"bytes", f.bytes}});
  std::cout << json{{"archive", a.archive}, {"pvd", r.run_pvd.string()},
                    {"time_axis", a.time},  {"encoding", a.ascii ? "ascii" : "binary"},
                    {"bytes", r.bytes},     {"seconds", seconds},
                    {"frames", frames}}
                   .dump(2)
            << std::endl;
  return 0;
}

}  // namespace

void register_export_command(CLI::App& app) {
  auto args = std::make_shared<ExportArgs>();
  CLI::App* cmd = app.add_subcommand(
      "export", "A run archive as VTK XML files and a ParaView time series (docs/paraview.md)");
  cmd->add_option("archive", args->archive, "The run's HDF5 archive (RUN.h5)")->required();
  cmd->add_option("--vtk", args->vtk,
                  "Folder for the VTK files: run.pvd, grains/centres/contacts/walls.pvd, frames/")
      ->required();
  cmd->add_option("--frames", args->options.frames,
                  "Frames to export: all (default), or indices, ranges A-B, last, every:K, "
                  "comma-separated (0 is the first frame)");
  auto* ascii = cmd->add_flag("--ascii", args->ascii,
                              "Values as text in the XML (larger, for reading by eye)");
  cmd->add_flag(
         "--binary", [args](std::int64_t) { args->ascii = false; },
         "Values as appended raw binary (the default)")
      ->excludes(ascii);
  cmd->add_option("--time", args->time,
                  "The time value of a frame in ParaView: strain (default) or time")
      ->check(CLI::IsMember({"strain", "time"}));
  cmd->add_option("--arc-segments", args->options.arc_segments,
                  "Straight segments per half turn of a grain's outline")
      ->check(CLI::Range(vtk::kMinArcSegments, vtk::kMaxArcSegments))
      ->capture_default_str();
  cmd->add_option("--class-width", args->options.class_width,
                  "Width of the lambda classes of shape_class (default 1)");
  cmd->add_option("--class-top", args->options.class_top,
                  "Top of the last lambda class (default: the largest lambda)");
  cmd->add_option("--threshold", args->options.force_threshold,
                  "Normal force above which a contact is active, for floating and active "
                  "(default 0)");
  cmd->callback([args] {
    try {
      std::exit(export_archive(*args));
    } catch (const std::exception& e) {
      std::cerr << "error: export: " << e.what() << "\n";
      std::exit(2);
    }
  });
}

}  // namespace granular
