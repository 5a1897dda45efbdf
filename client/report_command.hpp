// `granular report STUDY... --out DIR`: the studies' results and the microstructure of their
// runs' steady windows as figures, with the paper's stated values and trend checks (report/),
// written as one self-contained HTML file and the SVG and CSV of every figure
// (docs/campaign.md).
#pragma once

#include <CLI/CLI.hpp>
#include <iosfwd>
#include <string>
#include <vector>

#include "client/command.hpp"
#include "client/connection.hpp"

namespace granular::client {

struct ReportArgs {
  std::vector<std::string> studies;
  std::string out;  // folder, created when missing
  std::string title = "granular report";
  bool steady_only = false;  // only the figures of report/steady_figures.hpp
};

int write_report(Connection& connection, const ReportArgs& args, std::ostream& out,
                 std::ostream& err);

void register_report_command(CLI::App& app, Commands& commands);

}  // namespace granular::client
