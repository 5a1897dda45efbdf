// What every sub-command shares: how main finds and runs the one that was parsed, and the
// wording of the service's enums and records.
#pragma once

#include <google/protobuf/util/json_util.h>

#include <CLI/CLI.hpp>
#include <functional>
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "client/connection.hpp"
#include "granular/v1/service.pb.h"

namespace granular::client {

// A sub-command: its CLI11 app (main runs the one that was parsed) and what it does. It writes
// results to `out` (stdout) and progress and notices to `err` (stderr), returns the exit code,
// and throws ClientError or RpcError (rpc_error.hpp) on failure.
struct Command {
  CLI::App* app = nullptr;
  std::function<int(Connection&, std::ostream& out, std::ostream& err)> run;
  // True (after parsing) when this call talks to no server (e.g. a dry run): main then reads
  // no token or TLS file, and the connection it passes is never dialled.
  std::function<bool()> offline = nullptr;
};
using Commands = std::vector<Command>;

// "QUEUED", "RUNNING", ...: the enum name without its "RUN_STATE_" prefix.
inline std::string state_name(granular::v1::RunState state) {
  std::string name = granular::v1::RunState_Name(state);
  constexpr std::string_view prefix = "RUN_STATE_";
  if (name.rfind(prefix, 0) == 0) name.erase(0, prefix.size());
  return name.empty() ? std::to_string(static_cast<int>(state)) : name;
}

// "A", "B", "CUSTOM"; "-" when not set.
inline std::string case_name(granular::v1::Study::ShapeCase c) {
  if (c == granular::v1::Study::SHAPE_CASE_UNSPECIFIED) return "-";
  return granular::v1::Study::ShapeCase_Name(c);
}

inline int total_runs(const granular::v1::RunCounts& c) {
  return c.queued() + c.running() + c.succeeded() + c.failed() + c.cancelled();
}

// "2 queued, 1 running, 3 succeeded, 0 failed, 0 cancelled".
inline std::string counts_text(const granular::v1::RunCounts& c) {
  return std::to_string(c.queued()) + " queued, " + std::to_string(c.running()) + " running, " +
         std::to_string(c.succeeded()) + " succeeded, " + std::to_string(c.failed()) + " failed, " +
         std::to_string(c.cancelled()) + " cancelled";
}

// A message in protobuf's JSON form, indented by two, with every field present (also zeros and
// false), so scripts find the same keys in every answer.
inline std::string to_json(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.always_print_primitive_fields = true;
  std::string text;
  const auto status = google::protobuf::util::MessageToJsonString(message, &text, options);
  if (!status.ok()) throw std::runtime_error("cannot print as JSON: " + status.ToString());
  // Protobuf indents by one space; re-indented by two like the client's other JSON, in
  // protobuf's field order.
  return nlohmann::ordered_json::parse(text).dump(2);
}

}  // namespace granular::client
