// The study records: `submit`, `list`, `show` and `cancel`.
#pragma once

#include <CLI/CLI.hpp>
#include <iosfwd>
#include <optional>
#include <string>

#include "client/command.hpp"
#include "client/connection.hpp"
#include "client/watch_command.hpp"

namespace granular::client {

struct SubmitArgs {
  std::string path;                       // the study file, sent as its text
  std::optional<std::string> request_id;  // default: a fresh random id
  bool json = false;
  bool watch = false;
  WatchOptions watch_options;
};

struct ListArgs {
  std::string filter;
  int page_size = 0;  // 0: the server's default
  std::string page_token;
  bool all = false;  // follow next_page_token to the last page
  bool json = false;
};

struct ShowArgs {
  std::string id;  // "st-..." or "run-..."
  bool json = false;
};

struct CancelArgs {
  std::string id;
  bool json = false;
};

// A fresh request id, "cli-" and 32 random hex digits: each submit is a new study unless the
// caller passes --request-id to make a retry idempotent.
std::string random_request_id();

// The text of a study file. Throws ClientError (exit 2) naming the path when it cannot be read.
std::string read_study_file(const std::string& path);

int submit_study(Connection& connection, const SubmitArgs& args, std::ostream& out,
                 std::ostream& err);
int list_studies(Connection& connection, const ListArgs& args, std::ostream& out,
                 std::ostream& err);
int show_record(Connection& connection, const ShowArgs& args, std::ostream& out, std::ostream& err);
int cancel_study(Connection& connection, const CancelArgs& args, std::ostream& out,
                 std::ostream& err);

void register_study_commands(CLI::App& app, Commands& commands);

}  // namespace granular::client
