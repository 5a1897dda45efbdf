#include "client/study_commands.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <sstream>

#include "client/result_commands.hpp"
#include "client/rpc_error.hpp"
#include "client/table.hpp"
#include "study/study_json.hpp"

namespace granular::client {

namespace v1 = granular::v1;
using json = nlohmann::ordered_json;

namespace {

std::string run_note(const v1::RunRecord& run) {
  if (!run.reused_from().empty()) return "reused from " + run.reused_from();
  if (!run.last_error().empty()) return run.last_error();
  return "";
}

std::string progress_text(double strain, double target) {
  if (!(target > 0.0)) return fixed(strain, 3);
  return fixed(strain, 3) + "/" + fixed(target, 3) + " (" +
         std::to_string(static_cast<int>(std::floor(100.0 * std::min(1.0, strain / target)))) +
         "%)";
}

std::string runs_text(const v1::RunCounts& c) {
  std::string text = std::to_string(c.succeeded()) + "/" + std::to_string(total_runs(c));
  if (c.failed() > 0) text += ", " + std::to_string(c.failed()) + " failed";
  if (c.cancelled() > 0) text += ", " + std::to_string(c.cancelled()) + " cancelled";
  return text;
}

// Guards the paging loops against a server that hands back the token it was given.
void check_token_advances(const std::string& sent, const std::string& next) {
  if (!next.empty() && next == sent)
    throw ClientError(kExitFailure, "the server returned the same page token twice: " + next);
}

// Every run of a study, following the pages.
std::vector<v1::RunRecord> all_runs(Connection& connection, const std::string& study_id) {
  std::vector<v1::RunRecord> runs;
  v1::ListRunsRequest request;
  request.set_study_id(study_id);
  request.set_page_size(1000);
  for (;;) {
    grpc::ClientContext context;
    connection.prepare_unary(context);
    v1::ListRunsResponse response;
    check(connection.stub().ListRuns(&context, request, &response));
    runs.insert(runs.end(), response.runs().begin(), response.runs().end());
    check_token_advances(request.page_token(), response.next_page_token());
    if (response.next_page_token().empty()) return runs;
    request.set_page_token(response.next_page_token());
  }
}

std::string state_text(const v1::StudyRecord& study) {
  std::string s = state_name(study.state());
  if (study.cancel_requested()) s += " (cancel requested)";
  return s;
}

void print_study(const v1::StudyRecord& study, const std::vector<v1::RunRecord>& runs,
                 std::ostream& out) {
  Table fields({{""}, {""}});
  fields.add_row({"study", study.id()});
  fields.add_row({"name", study.study().name()});
  fields.add_row({"request id", study.request_id()});
  fields.add_row({"case", case_name(study.study().case_())});
  fields.add_row({"state", state_text(study)});
  fields.add_row({"created", format_time_ms(study.create_time_ms())});
  fields.add_row({"runs", std::to_string(total_runs(study.counts())) + " (" +
                              counts_text(study.counts()) + ")"});
  out << fields.render();
  if (!study.study().description().empty())
    out << "\ndescription:\n" << study.study().description() << '\n';
  // Re-indented like every other JSON the client prints; ordered, so the file's field order
  // stays.
  out << "\nparameters (defaults filled in):\n"
      << nlohmann::ordered_json::parse(granular::study_to_json(study.study())).dump(2) << '\n';

  Table table({{"NAME"},
               {"RUN"},
               {"STATE"},
               {"ATTEMPTS", Align::Right},
               {"PROGRESS"},
               {"LAST ERROR"},
               {"REUSED FROM"}});
  for (const v1::RunRecord& run : runs)
    table.add_row({run.name(), run.id(), state_name(run.state()),
                   std::to_string(run.attempts()) + "/" + std::to_string(run.max_attempts()),
                   progress_text(run.progress_strain(), run.target_strain()), run.last_error(),
                   run.reused_from()});
  out << '\n' << table.render();
}

void print_run(const v1::RunRecord& run, const v1::RunResult* result, std::ostream& out) {
  Table fields({{""}, {""}});
  fields.add_row({"run", run.id()});
  fields.add_row({"study", run.study_id()});
  fields.add_row({"name", run.name()});
  fields.add_row({"size span", exact_number(run.size_span())});
  fields.add_row({"seed", std::to_string(run.seed())});
  fields.add_row({"state", state_name(run.state())});
  fields.add_row(
      {"attempts", std::to_string(run.attempts()) + " of " + std::to_string(run.max_attempts())});
  fields.add_row({"progress", progress_text(run.progress_strain(), run.target_strain())});
  fields.add_row({"worker", run.lease_owner().empty() ? "-" : run.lease_owner()});
  fields.add_row({"last error", run.last_error().empty() ? "-" : run.last_error()});
  fields.add_row({"reused from", run.reused_from().empty() ? "-" : run.reused_from()});
  fields.add_row({"params hash", run.params_hash()});
  fields.add_row({"created", format_time_ms(run.create_time_ms())});
  fields.add_row({"started", format_time_ms(run.start_time_ms())});
  fields.add_row({"finished", format_time_ms(run.finish_time_ms())});
  out << fields.render();
  if (result != nullptr) out << '\n' << render_result_block(*result);
}

json as_json(const google::protobuf::Message& message) {
  return json::parse(to_json(message));
}

}  // namespace

std::string random_request_id() {
  std::random_device device;
  std::string id = "cli-";
  static constexpr char hex[] = "0123456789abcdef";
  for (int i = 0; i < 4; ++i) {
    const std::uint32_t word = device();
    for (int nibble = 0; nibble < 8; ++nibble)
      id += hex[(word >> (4 * nibble)) & 0xFU];
  }
  return id;
}

std::string read_study_file(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(path, ec))
    throw ClientError(kExitBadRequest, "cannot read " + path + ": is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ClientError(kExitBadRequest, "cannot read " + path + ": " + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ClientError(kExitBadRequest, "cannot read " + path);
  // gRPC refuses a string field that is not UTF-8 with a bare INTERNAL: say where it breaks.
  std::string bytes = text.str();
  if (const std::size_t bad = first_invalid_utf8(bytes); bad != std::string::npos)
    throw ClientError(kExitBadRequest, path + ": not UTF-8 at byte " + std::to_string(bad));
  return bytes;
}

int submit_study(Connection& connection, const SubmitArgs& args, std::ostream& out,
                 std::ostream& err) {
  v1::SubmitStudyRequest request;
  request.set_study_json(read_study_file(args.path));
  request.set_request_id(args.request_id ? *args.request_id : random_request_id());

  grpc::ClientContext context;
  connection.prepare_unary(context);
  v1::SubmitStudyResponse response;
  const grpc::Status status = connection.stub().SubmitStudy(&context, request, &response);
  // A submit that timed out or lost its connection may have created the study: retrying with
  // the same id is safe, a plain retry might make a second study.
  if (!status.ok() && status.error_code() != grpc::StatusCode::INVALID_ARGUMENT)
    err << "request id " << request.request_id() << ": to retry safely, add --request-id "
        << request.request_id() << '\n';
  check(status);

  const v1::StudyRecord& study = response.study();
  if (args.json) {
    out << to_json(response) << '\n';
  } else {
    if (response.existed())
      out << "request id " << request.request_id() << " was seen before: nothing new created\n";
    out << "study " << study.id();
    if (!study.study().name().empty()) out << " \"" << study.study().name() << '"';
    // run_count is 0 from a server that sent every run.
    const int count = std::max(response.run_count(), response.runs_size());
    out << ": " << count << (count == 1 ? " run" : " runs") << '\n';
    Table table({{"NAME"}, {"RUN"}, {"STATE"}, {"NOTE"}});
    for (const v1::RunRecord& run : response.runs())
      table.add_row({run.name(), run.id(), state_name(run.state()), run_note(run)});
    out << table.render();
    if (count > response.runs_size())
      out << "... and " << count - response.runs_size() << " more: granular show " << study.id()
          << '\n';
  }
  out << std::flush;
  if (args.watch) return watch_study(connection, study.id(), args.watch_options, err);
  return 0;
}

int list_studies(Connection& connection, const ListArgs& args, std::ostream& out,
                 std::ostream& err) {
  v1::ListStudiesRequest request;
  request.set_filter(args.filter);
  request.set_page_size(args.page_size);
  request.set_page_token(args.page_token);
  v1::ListStudiesResponse all;
  for (;;) {
    grpc::ClientContext context;
    connection.prepare_unary(context);
    v1::ListStudiesResponse page;
    check(connection.stub().ListStudies(&context, request, &page));
    all.mutable_studies()->MergeFrom(page.studies());
    all.set_next_page_token(page.next_page_token());
    check_token_advances(request.page_token(), page.next_page_token());
    if (!args.all || page.next_page_token().empty()) break;
    request.set_page_token(page.next_page_token());
  }

  if (args.json) {
    out << to_json(all) << '\n';
  } else {
    Table table({{"ID"}, {"NAME"}, {"CASE"}, {"STATE"}, {"RUNS"}, {"CREATED"}});
    for (const v1::StudyRecord& s : all.studies())
      table.add_row({s.id(), s.study().name(), case_name(s.study().case_()), state_text(s),
                     runs_text(s.counts()), format_time_ms(s.create_time_ms())});
    if (table.rows() == 0)
      err << "no studies" << (args.filter.empty() ? "" : " match " + args.filter) << '\n';
    else
      out << table.render();
  }
  if (!args.all && !all.next_page_token().empty())
    err << "more studies: --all, or --page-token " << all.next_page_token() << '\n';
  return 0;
}

int show_record(Connection& connection, const ShowArgs& args, std::ostream& out, std::ostream&) {
  if (args.id.rfind("st-", 0) == 0) {
    const v1::StudyRecord study = fetch_study(connection, args.id);
    const std::vector<v1::RunRecord> runs = all_runs(connection, args.id);
    if (args.json) {
      json doc{{"study", as_json(study)}, {"runs", json::array()}};
      for (const auto& run : runs)
        doc["runs"].push_back(as_json(run));
      out << doc.dump(2) << '\n';
    } else {
      print_study(study, runs, out);
    }
    return 0;
  }
  if (args.id.rfind("run-", 0) == 0) {
    v1::GetRunRequest request;
    request.set_id(args.id);
    grpc::ClientContext context;
    connection.prepare_unary(context);
    v1::RunRecord run;
    check(connection.stub().GetRun(&context, request, &run));
    // A run's result comes with its study's results: there is no call for one result.
    std::optional<v1::RunResult> result;
    if (run.state() == v1::RUN_STATE_SUCCEEDED) {
      const v1::GetResultsResponse results = fetch_results(connection, run.study_id());
      for (const v1::RunResult& r : results.results())
        if (r.run_id() == run.id()) result = r;
    }
    if (args.json) {
      json doc{{"run", as_json(run)}, {"result", result ? as_json(*result) : json()}};
      out << doc.dump(2) << '\n';
    } else {
      print_run(run, result ? &*result : nullptr, out);
    }
    return 0;
  }
  throw ClientError(kExitBadRequest,
                    "'" + args.id + "' is neither a study id (st-...) nor a run id (run-...)");
}

int cancel_study(Connection& connection, const CancelArgs& args, std::ostream& out, std::ostream&) {
  v1::CancelStudyRequest request;
  request.set_id(args.id);
  grpc::ClientContext context;
  connection.prepare_unary(context);
  v1::StudyRecord study;
  check(connection.stub().CancelStudy(&context, request, &study));
  if (args.json)
    out << to_json(study) << '\n';
  else
    out << "cancel requested: study " << study.id() << ' ' << state_name(study.state()) << ", "
        << counts_text(study.counts()) << '\n';
  return 0;
}

void register_study_commands(CLI::App& app, Commands& commands) {
  {
    auto args = std::make_shared<SubmitArgs>();
    CLI::App* sub = app.add_subcommand("submit", "Submit a study file (the server checks it)");
    sub->add_option("STUDY", args->path, "Study file, protobuf JSON (docs/examples/)")->required();
    sub->add_option("--request-id", args->request_id,
                    "Idempotency key: a second submit with the same id creates nothing "
                    "(default: a fresh random id)")
        ->check([](const std::string& id) {
          return id.empty() || id.size() > 128 ? std::string("1 to 128 bytes") : std::string();
        });
    sub->add_flag("--json", args->json, "Print the response as JSON");
    sub->add_flag("--watch", args->watch, "Then watch the study until it ends");
    register_watch_options(*sub, args->watch_options);
    commands.push_back({sub, [args](Connection& c, std::ostream& out, std::ostream& err) {
                          return submit_study(c, *args, out, err);
                        }});
  }
  {
    auto args = std::make_shared<ListArgs>();
    CLI::App* sub = app.add_subcommand("list", "List studies (paged, filtered)");
    sub->add_option("--filter", args->filter, "e.g. state=RUNNING, name=paper-A");
    sub->add_option("--page-size", args->page_size, "Studies per page (server default 50)")
        ->check(CLI::Range(1, 1000));
    sub->add_option("--page-token", args->page_token, "Start at this page (from a previous list)");
    sub->add_flag("--all", args->all, "Follow the pages to the last");
    sub->add_flag("--json", args->json, "Print the response as JSON");
    commands.push_back({sub, [args](Connection& c, std::ostream& out, std::ostream& err) {
                          return list_studies(c, *args, out, err);
                        }});
  }
  {
    auto args = std::make_shared<ShowArgs>();
    CLI::App* sub = app.add_subcommand("show", "Show a study (st-...) or a run (run-...)");
    sub->add_option("ID", args->id, "Study or run id")->required();
    sub->add_flag("--json", args->json, "Print as JSON");
    commands.push_back({sub, [args](Connection& c, std::ostream& out, std::ostream& err) {
                          return show_record(c, *args, out, err);
                        }});
  }
  {
    auto args = std::make_shared<CancelArgs>();
    CLI::App* sub = app.add_subcommand("cancel", "Cancel a study's runs that have not ended");
    sub->add_option("STUDY", args->id, "Study id (st-...)")->required();
    sub->add_flag("--json", args->json, "Print the study record as JSON");
    commands.push_back({sub, [args](Connection& c, std::ostream& out, std::ostream& err) {
                          return cancel_study(c, *args, out, err);
                        }});
  }
}

}  // namespace granular::client
