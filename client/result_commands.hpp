// A study's numbers: `results` (the steady state of every run) and `series` (one run's time
// series, page by page).
#pragma once

#include <CLI/CLI.hpp>
#include <iosfwd>
#include <string>
#include <vector>

#include "client/command.hpp"
#include "client/connection.hpp"
#include "granular/v1/service.pb.h"

namespace granular::client {

enum class ResultsFormat { Table, Csv, Json };

struct ResultsArgs {
  std::string study_id;
  ResultsFormat format = ResultsFormat::Table;
};

struct SeriesArgs {
  std::string run_id;
  int page_size = 10000;  // rows per call
};

granular::v1::GetResultsResponse fetch_results(Connection& connection, const std::string& study_id);
// The stored study (every default filled in), by GetStudy.
granular::v1::StudyRecord fetch_study(Connection& connection, const std::string& study_id);

// The steady-state table: case, S, seed, ν, q/p, Z, c0 as "mean ± std", then the pending runs.
std::string render_results_table(const granular::v1::GetResultsResponse& results);
// The same as CSV, mean and std in columns of their own; pending runs are not rows.
std::string render_results_csv(const granular::v1::GetResultsResponse& results);
// One run's steady state and compression, for `show run-...`.
std::string render_result_block(const granular::v1::RunResult& result);

// The CSV header of a time series: MetricRow's field names in field order, and one row.
std::vector<std::string> series_header();
std::vector<std::string> series_values(const granular::v1::MetricRow& row);

int show_results(Connection& connection, const ResultsArgs& args, std::ostream& out,
                 std::ostream& err);
// Writes the series as CSV while it pages, so a long series never sits whole in memory.
int write_series(Connection& connection, const SeriesArgs& args, std::ostream& out,
                 std::ostream& err);

void register_result_commands(CLI::App& app, Commands& commands);

}  // namespace granular::client
