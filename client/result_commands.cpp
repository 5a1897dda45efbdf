#include "client/result_commands.hpp"

#include <google/protobuf/descriptor.h>

#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "client/rpc_error.hpp"
#include "client/table.hpp"
#include "study/study_runs.hpp"

namespace granular::client {

namespace v1 = granular::v1;
namespace pb = google::protobuf;

namespace {

// Decimals of the table: enough to see the differences between runs, not the noise.
constexpr int kDecimals = 4;

std::string ms(const v1::MeanStd& m) {
  return format_mean_std(m.mean(), m.std(), kDecimals);
}

// With its sign always shown, so that a column of small differences lines up.
std::string signed_fixed(double v, int decimals) {
  return (v >= 0.0 ? "+" : "") + fixed(v, decimals);
}

// The NOTE column: where a reused result came from, and run health's warnings by check name
// (`show` prints them whole).
std::string note(const v1::RunResult& r) {
  std::string out = r.reused_from().empty() ? "" : "reused from " + r.reused_from();
  if (r.warnings_size() > 0) {
    out += out.empty() ? "warning: " : "; warning: ";
    for (int i = 0; i < r.warnings_size(); ++i) {
      const std::string& w = r.warnings(i);
      out += (i ? ", " : "") + w.substr(0, w.find(':'));
    }
  }
  return out;
}

}  // namespace

v1::StudyRecord fetch_study(Connection& connection, const std::string& study_id) {
  v1::GetStudyRequest request;
  request.set_id(study_id);
  grpc::ClientContext context;
  connection.prepare_unary(context);
  v1::StudyRecord study;
  check(connection.stub().GetStudy(&context, request, &study));
  return study;
}

v1::GetResultsResponse fetch_results(Connection& connection, const std::string& study_id) {
  v1::GetResultsRequest request;
  request.set_study_id(study_id);
  grpc::ClientContext context;
  connection.prepare_unary(context);
  v1::GetResultsResponse response;
  check(connection.stub().GetResults(&context, request, &response));
  return response;
}

std::string render_results_table(const v1::GetResultsResponse& results) {
  // A run named other than by its case, S and seed (a scaling study's scaled samples,
  // "A-S0.600-seed1-parallel") is told apart by its name, in a first column.
  bool named = false;
  for (const v1::RunResult& r : results.results()) {
    RunParams plain;  // what run_name makes of the run's case, S and seed alone
    try {
      plain.shape_case = shape_case_of(r.shape_case());
    } catch (const StudyError&) {  // a case this client does not know: shown by name
      named = true;
      continue;
    }
    plain.size_span = r.size_span();
    plain.seed = r.seed();
    named = named || r.name() != run_name(plain);
  }
  std::vector<Column> columns = {{"CASE"},
                                 {"S", Align::Right},
                                 {"SEED", Align::Right},
                                 {"ν", Align::PlusMinus},
                                 {"q/p", Align::PlusMinus},
                                 {"Z", Align::PlusMinus},
                                 {"c0", Align::PlusMinus},
                                 {"Δσyy/P", Align::Right},
                                 {"Δσxy/P", Align::Right},
                                 {"F_unb", Align::Right},
                                 {"NOTE"}};
  if (named) columns.insert(columns.begin(), Column{"NAME"});
  Table table(columns);
  // The solve's own checks (docs/accuracy.md, "Solver error"): the window's mean contact
  // stress minus wall load, over P, and the grains' mean unbalanced force over the mean
  // contact force.
  for (const v1::RunResult& r : results.results()) {
    std::vector<std::string> row = {case_name(r.shape_case()),
                                    fixed(r.size_span(), 3),
                                    std::to_string(r.seed()),
                                    ms(r.solid_fraction()),
                                    ms(r.q_over_p()),
                                    ms(r.coordination()),
                                    ms(r.floating_fraction()),
                                    signed_fixed(r.balance_yy().mean(), 3),
                                    signed_fixed(r.balance_xy().mean(), 3),
                                    fixed(r.unbalanced_mean().mean(), 3),
                                    note(r)};
    if (named) row.insert(row.begin(), r.name());
    table.add_row(row);
  }
  std::string out = table.rows() > 0 ? table.render() : "no results yet\n";
  if (results.pending_size() > 0) {
    out += "\npending:\n";
    Table pending({{"NAME"}, {"RUN"}, {"STATE"}, {"STRAIN", Align::Right}, {"LAST ERROR"}});
    for (const v1::RunRecord& run : results.pending())
      pending.add_row({run.name(), run.id(), state_name(run.state()),
                       fixed(run.progress_strain(), 3) + "/" + fixed(run.target_strain(), 3),
                       run.last_error()});
    out += pending.render();
  }
  return out;
}

std::string render_results_csv(const v1::GetResultsResponse& results) {
  std::string out = csv_line({"run_id",
                              "name",
                              "case",
                              "size_span",
                              "seed",
                              "from_strain",
                              "rows",
                              "solid_fraction_mean",
                              "solid_fraction_std",
                              "q_over_p_mean",
                              "q_over_p_std",
                              "p_mean",
                              "p_std",
                              "coordination_mean",
                              "coordination_std",
                              "floating_fraction_mean",
                              "floating_fraction_std",
                              "balance_yy_mean",
                              "balance_yy_std",
                              "balance_xy_mean",
                              "balance_xy_std",
                              "unbalanced_mean_mean",
                              "unbalanced_mean_std",
                              "unbalanced_max_mean",
                              "unbalanced_max_std",
                              "capped_fraction",
                              "reused_from",
                              "warnings"});
  for (const v1::RunResult& r : results.results()) {
    std::vector<std::string> f = {r.run_id(),
                                  r.name(),
                                  case_name(r.shape_case()),
                                  exact_number(r.size_span()),
                                  std::to_string(r.seed()),
                                  exact_number(r.from_strain()),
                                  std::to_string(r.rows())};
    for (const v1::MeanStd* m :
         {&r.solid_fraction(), &r.q_over_p(), &r.p(), &r.coordination(), &r.floating_fraction(),
          &r.balance_yy(), &r.balance_xy(), &r.unbalanced_mean(), &r.unbalanced_max()}) {
      f.push_back(exact_number(m->mean()));
      f.push_back(exact_number(m->std()));
    }
    f.push_back(exact_number(r.capped_fraction()));
    f.push_back(r.reused_from());
    std::string warnings;
    for (int i = 0; i < r.warnings_size(); ++i)
      warnings += (i ? "; " : "") + r.warnings(i);
    f.push_back(warnings);
    out += csv_line(f);
  }
  return out;
}

std::string render_result_block(const v1::RunResult& r) {
  std::string out = "steady state (from strain " + fixed(r.from_strain(), 3) + ", " +
                    std::to_string(r.rows()) + " rows)";
  if (!r.reused_from().empty()) out += ", reused from " + r.reused_from();
  out += ":\n";
  Table table({{""}, {"", Align::PlusMinus}});
  table.add_row({"  ν", ms(r.solid_fraction())});
  table.add_row({"  q/p", ms(r.q_over_p())});
  table.add_row({"  p", ms(r.p())});
  table.add_row({"  Z", ms(r.coordination())});
  table.add_row({"  c0", ms(r.floating_fraction())});
  out += table.render();
  for (const std::string& w : r.warnings())
    out += "warning: " + w + '\n';
  out += "solve check: σyy - wall " + ms(r.balance_yy()) + " P, σxy - wall " + ms(r.balance_xy()) +
         " P; unbalanced force " + ms(r.unbalanced_mean()) + " (largest " + ms(r.unbalanced_max()) +
         ") of the mean contact force; " + fixed(100.0 * r.capped_fraction(), 2) +
         " % of steps at the sweep cap\n";
  out += "compression: " + std::to_string(r.compression_steps()) + " steps, " +
         (r.compression_reached() ? "reached" : "NOT reached") + ", ν " +
         fixed(r.compression_solid_fraction(), kDecimals) + ", σxx/σyy " +
         fixed(r.compression_sxx_over_syy(), kDecimals) + '\n';
  if (!r.details_json().empty()) {
    // Pretty when it parses; as sent otherwise, since it is the worker's free-form report.
    const auto details = nlohmann::ordered_json::parse(r.details_json(), nullptr, false);
    out += "details:\n" + (details.is_discarded() ? r.details_json() : details.dump(2)) + '\n';
  }
  return out;
}

std::vector<std::string> series_header() {
  const pb::Descriptor* d = v1::MetricRow::descriptor();
  std::vector<std::string> names;
  for (int i = 0; i < d->field_count(); ++i)
    names.push_back(d->field(i)->name());
  return names;
}

std::vector<std::string> series_values(const v1::MetricRow& row) {
  // By reflection, so that a field added to MetricRow is a column without a change here.
  const pb::Descriptor* d = v1::MetricRow::descriptor();
  const pb::Reflection* r = v1::MetricRow::GetReflection();
  std::vector<std::string> values;
  for (int i = 0; i < d->field_count(); ++i) {
    const pb::FieldDescriptor* f = d->field(i);
    switch (f->cpp_type()) {
      case pb::FieldDescriptor::CPPTYPE_INT32:
        values.push_back(std::to_string(r->GetInt32(row, f)));
        break;
      case pb::FieldDescriptor::CPPTYPE_INT64:
        values.push_back(std::to_string(r->GetInt64(row, f)));
        break;
      case pb::FieldDescriptor::CPPTYPE_DOUBLE:
        values.push_back(exact_number(r->GetDouble(row, f)));
        break;
      default:
        throw std::logic_error("MetricRow field of an unexpected type: " + f->name());
    }
  }
  return values;
}

int show_results(Connection& connection, const ResultsArgs& args, std::ostream& out,
                 std::ostream& err) {
  const v1::GetResultsResponse results = fetch_results(connection, args.study_id);
  switch (args.format) {
    case ResultsFormat::Table:
      out << render_results_table(results);
      break;
    case ResultsFormat::Csv:
      out << render_results_csv(results);
      // Not in the CSV, which holds results only; but a reader must know it is partial.
      if (results.pending_size() > 0) err << results.pending_size() << " runs have no result yet\n";
      break;
    case ResultsFormat::Json:
      out << to_json(results) << '\n';
      break;
  }
  return 0;
}

int write_series(Connection& connection, const SeriesArgs& args, std::ostream& out,
                 std::ostream& err) {
  v1::GetSeriesRequest request;
  request.set_run_id(args.run_id);
  request.set_page_size(args.page_size);
  long long rows = 0;
  for (bool first = true;; first = false) {
    grpc::ClientContext context;
    connection.prepare_unary(context);
    v1::GetSeriesResponse page;
    check(connection.stub().GetSeries(&context, request, &page));
    // The header once the run is known to exist: an error leaves stdout empty.
    if (first) out << csv_line(series_header());
    for (const v1::MetricRow& row : page.rows())
      out << csv_line(series_values(row));
    rows += page.rows_size();
    if (page.next_page_token().empty()) break;
    if (page.next_page_token() == request.page_token())
      throw ClientError(kExitFailure, "the server returned the same page token twice");
    request.set_page_token(page.next_page_token());
  }
  out << std::flush;
  if (!out) throw ClientError(kExitFailure, "cannot write the series");
  if (rows == 0) err << "run " << args.run_id << " has no time series yet\n";
  return 0;
}

void register_result_commands(CLI::App& app, Commands& commands) {
  {
    auto args = std::make_shared<ResultsArgs>();
    CLI::App* sub =
        app.add_subcommand("results", "Steady-state values of a study's runs (mean ± std)");
    sub->add_option("STUDY", args->study_id, "Study id (st-...)")->required();
    auto* csv = sub->add_flag_callback(
        "--csv", [args] { args->format = ResultsFormat::Csv; }, "CSV, mean and std apart");
    auto* js = sub->add_flag_callback(
        "--json", [args] { args->format = ResultsFormat::Json; }, "The response as JSON");
    csv->excludes(js);
    commands.push_back({sub, [args](Connection& c, std::ostream& out, std::ostream& err) {
                          return show_results(c, *args, out, err);
                        }});
  }
  {
    auto args = std::make_shared<SeriesArgs>();
    CLI::App* sub = app.add_subcommand("series", "A run's time series as CSV");
    sub->add_option("RUN", args->run_id, "Run id (run-...)")->required();
    // CSV is the only format; the flag is accepted so scripts may say what they expect.
    sub->add_flag_callback(
        "--csv", [] {}, "CSV (the default)");
    sub->add_option("--page-size", args->page_size, "Rows per call (default 10000)")
        ->check(CLI::Range(1, 100000));
    commands.push_back({sub, [args](Connection& c, std::ostream& out, std::ostream& err) {
                          return write_series(c, *args, out, err);
                        }});
  }
}

}  // namespace granular::client
