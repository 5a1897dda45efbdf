#include "client/frame_commands.hpp"

#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "client/output_file.hpp"
#include "client/rpc_error.hpp"
#include "client/table.hpp"

namespace granular::client {

namespace v1 = granular::v1;

namespace {

void add_frame_options(CLI::App& sub, FrameChoice& choice) {
  auto* frame = sub.add_option("--frame", choice.frame, "last: the last stored frame (default)")
                    ->check(CLI::IsMember({"last"}));
  auto* strain = sub.add_option("--strain", choice.strain, "The frame nearest this shear strain")
                     ->check(CLI::NonNegativeNumber);
  auto* index = sub.add_option("--index", choice.index, "The frame at this position, 0-based")
                    ->check(CLI::NonNegativeNumber);
  frame->excludes(strain)->excludes(index);
  strain->excludes(index);
}

// Goes to stderr, so stdout holds the JSON or SVG alone.
void say_frame(std::ostream& err, const std::string& run_id, int index, int count, double strain,
               std::int64_t step) {
  err << "run " << run_id << ": frame " << index;
  if (count > 0) err << " of " << count;
  err << ", strain " << fixed(strain, 4);
  if (step > 0) err << ", step " << step;
  err << '\n';
}

}  // namespace

v1::FrameSelector make_selector(const FrameChoice& choice) {
  v1::FrameSelector selector;
  if (choice.strain)
    selector.set_strain(*choice.strain);
  else if (choice.index)
    selector.set_index(*choice.index);
  else
    selector.set_last(true);  // said rather than left to the server's default
  return selector;
}

int query_frame(Connection& connection, const QueryArgs& args, std::ostream& out,
                std::ostream& err) {
  v1::QueryFrameRequest request;
  request.set_run_id(args.run_id);
  if (args.from_strain)
    request.set_from_strain(*args.from_strain);
  else
    *request.mutable_frame() = make_selector(args.frame);
  request.set_what(args.what);
  if (args.bins) request.set_bins(*args.bins);
  if (args.class_width) request.set_class_width(*args.class_width);

  grpc::ClientContext context;
  connection.prepare_unary(context);
  v1::QueryFrameResponse response;
  check(connection.stub().QueryFrame(&context, request, &response));
  if (response.window_frames() > 0)
    err << "run " << args.run_id << ": a window of " << response.window_frames()
        << " frames from frame " << response.frame_index() << " of " << response.frame_count()
        << ", strain " << fixed(response.strain(), 4) << '\n';
  else
    say_frame(err, args.run_id, response.frame_index(), response.frame_count(), response.strain(),
              response.step());
  const auto analysis = nlohmann::ordered_json::parse(response.analysis_json(), nullptr, false);
  if (analysis.is_discarded()) {
    // Still worth having: the text is the server's, shown as it came.
    spdlog::warn("the server's analysis is not valid JSON; printed as received");
    out << response.analysis_json() << '\n';
  } else {
    out << analysis.dump(2) << '\n';
  }
  return 0;
}

int get_picture(Connection& connection, const PictureArgs& args, std::ostream& out,
                std::ostream& err) {
  v1::GetPictureRequest request;
  request.set_run_id(args.run_id);
  *request.mutable_frame() = make_selector(args.frame);
  request.set_colouring(args.colour);
  request.set_hide_forces(args.no_forces);
  if (args.width_px) request.set_width_px(*args.width_px);

  grpc::ClientContext context;
  connection.prepare_unary(context);
  v1::GetPictureResponse response;
  check(connection.stub().GetPicture(&context, request, &response));
  say_frame(err, args.run_id, response.frame_index(), 0, response.strain(), 0);

  if (args.output.empty()) {
    out << response.svg() << std::flush;
    if (!out) throw ClientError(kExitFailure, "cannot write the picture to stdout");
    return 0;
  }
  const std::filesystem::path path(args.output);
  write_output_file(path, response.svg());
  err << "wrote " << path.string() << '\n';
  return 0;
}

void register_frame_commands(CLI::App& app, Commands& commands) {
  {
    auto args = std::make_shared<QueryArgs>();
    CLI::App* sub =
        app.add_subcommand("query", "Microstructure of a stored frame (JSON): fabric, stress...");
    sub->add_option("RUN", args->run_id, "Run id (run-...)")->required();
    add_frame_options(*sub, args->frame);
    sub->add_option("--what", args->what, "What to compute (default all)")
        ->check(CLI::IsMember({"fabric", "classes", "stress", "orientation", "all"}));
    sub->add_option("--bins", args->bins, "Angular bins on [0, π) (server default 36)")
        ->check(CLI::Range(1, 100000));
    sub->add_option("--class-width", args->class_width,
                    "Width of the elongation classes (server default 1)")
        ->check(CLI::PositiveNumber);
    auto* window = sub->add_option("--from-strain", args->from_strain,
                                   "A window instead of one frame: every stored frame from this "
                                   "strain on, analysed together (means, spreads, pooled fits)")
                       ->check(CLI::NonNegativeNumber);
    for (const char* one : {"--frame", "--strain", "--index"})
      window->excludes(sub->get_option(one));
    commands.push_back({sub, [args](Connection& c, std::ostream& out, std::ostream& err) {
                          return query_frame(c, *args, out, err);
                        }});
  }
  {
    auto args = std::make_shared<PictureArgs>();
    CLI::App* sub = app.add_subcommand("picture", "SVG picture of a stored frame");
    sub->add_option("RUN", args->run_id, "Run id (run-...)")->required();
    add_frame_options(*sub, args->frame);
    sub->add_option("--colour", args->colour,
                    "activity (floating grains dark), lambda (by elongation) or none")
        ->check(CLI::IsMember({"activity", "lambda", "none"}));
    sub->add_flag("--no-forces", args->no_forces, "Leave out the force network");
    sub->add_option("--width", args->width_px, "Picture width in pixels")
        ->check(CLI::PositiveNumber);
    sub->add_option("-o,--output", args->output, "Write to this file instead of stdout");
    commands.push_back({sub, [args](Connection& c, std::ostream& out, std::ostream& err) {
                          return get_picture(c, *args, out, err);
                        }});
  }
}

}  // namespace granular::client
