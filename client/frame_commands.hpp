// A stored frame of a run's archive: `query` (its microstructure, computed by the server) and
// `picture` (an SVG of the sample and its force network).
#pragma once

#include <CLI/CLI.hpp>
#include <iosfwd>
#include <optional>
#include <string>

#include "client/command.hpp"
#include "client/connection.hpp"
#include "granular/v1/service.pb.h"

namespace granular::client {

// Which frame, from --frame last | --strain X | --index K (at most one; default: the last).
struct FrameChoice {
  std::optional<std::string> frame;  // "last", the only value
  std::optional<double> strain;
  std::optional<int> index;
};

granular::v1::FrameSelector make_selector(const FrameChoice& choice);

struct QueryArgs {
  std::string run_id;
  FrameChoice frame;
  std::string what = "all";
  std::optional<int> bins;            // server default 36
  std::optional<double> class_width;  // server default 1
  std::optional<double> from_strain;  // a window: every frame from this strain on
};

struct PictureArgs {
  std::string run_id;
  FrameChoice frame;
  std::string colour = "activity";
  bool no_forces = false;
  std::optional<double> width_px;
  std::string output;  // empty: stdout
};

int query_frame(Connection& connection, const QueryArgs& args, std::ostream& out,
                std::ostream& err);
int get_picture(Connection& connection, const PictureArgs& args, std::ostream& out,
                std::ostream& err);

void register_frame_commands(CLI::App& app, Commands& commands);

}  // namespace granular::client
