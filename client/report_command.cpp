#include "client/report_command.hpp"

#include <spdlog/spdlog.h>
#include <algorithm>
#include <chrono>
#include <ctime>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <ostream>
#include <set>
#include <stdexcept>

#include "client/output_file.hpp"
#include "client/report_analysis.hpp"
#include "client/report_scaling.hpp"
#include "client/result_commands.hpp"
#include "client/rpc_error.hpp"
#include "client/table.hpp"
#include "report/html_report.hpp"
#include "report/microstructure_figures.hpp"
#include "report/scaling_figures.hpp"
#include "report/steady_figures.hpp"

namespace granular::client {

namespace v1 = granular::v1;
namespace fs = std::filesystem;

namespace {

report::MeanStd mean_std(const v1::MeanStd& m) {
  return {m.mean(), m.std()};
}

std::string now_text() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%d %H:%M UTC", &tm);
  return text;
}

// What one study's runs ran with, in a line.
std::string settings_line(const v1::StudyRecord& record) {
  const v1::Study& s = record.study();
  return record.id() + ": " + std::to_string(s.particles()) + " grains, lambda " +
         fixed(s.lambda_min(), 1) + " to " + fixed(s.lambda_max(), 1) + ", friction " +
         fixed(s.friction(), 2) + " (walls " + fixed(s.wall_friction(), 2) + "), I " +
         fixed(s.inertial_number(), 4) + ", shear to " + fixed(s.target_strain(), 2) + ", dt " +
         fixed(s.solver().time_step(), 4) + ", tolerance " + fixed(s.solver().tolerance(), 7) +
         ", solver " + s.solver().method() + ", " + std::to_string(s.seeds_size()) +
         (s.seeds_size() == 1 ? " seed" : " seeds") +
         (s.has_scaling() ? ", scaled samples cut at u = " + fixed(s.scaling().cut(), 3) +
                                " (the prototype's grains: the count above)"
                          : std::string());
}

// The pictures of samples (as the paper's Figs. 7 and 11): per case, the first seed's last frame at
// the spans nearest 0, 0.4, 0.7 and 0.8, floating grains dark and the force network drawn.
std::vector<report::Figure> sample_pictures(Connection& connection,
                                            const std::vector<report::RunSteady>& runs) {
  std::vector<report::Figure> out;
  for (const ShapeCase c : {ShapeCase::A, ShapeCase::B}) {
    std::set<const report::RunSteady*> chosen;
    for (const double want : {0.0, 0.4, 0.7, 0.8}) {
      const report::RunSteady* best = nullptr;
      for (const report::RunSteady& r : runs) {
        if (r.shape_case != c) continue;
        const double d = std::abs(r.size_span - want);
        if (!best || d < std::abs(best->size_span - want) - 1e-9 ||
            (std::abs(d - std::abs(best->size_span - want)) <= 1e-9 && r.seed < best->seed))
          best = &r;
      }
      if (best) chosen.insert(best);
    }
    std::vector<const report::RunSteady*> ordered(chosen.begin(), chosen.end());
    std::sort(ordered.begin(), ordered.end(),
              [](const auto* a, const auto* b) { return a->size_span < b->size_span; });
    for (const report::RunSteady* r : ordered) {
      v1::GetPictureRequest request;
      request.set_run_id(r->run_id);
      request.mutable_frame()->set_last(true);
      request.set_colouring("activity");
      request.set_width_px(420);
      v1::GetPictureResponse response;
      grpc::ClientContext context;
      connection.prepare_unary(context);
      check(connection.stub().GetPicture(&context, request, &response));
      report::Figure f;
      f.id = std::string("sample_") + to_string(c) + "_S" + fixed(r->size_span, 2);
      f.title = std::string("Case ") + to_string(c) + ", S = " + fixed(r->size_span, 2) +
                ", seed " + std::to_string(r->seed) + ", at strain " + fixed(response.strain(), 2) +
                ": floating grains dark, the force network as bars (paper Figs. 7 and 11)";
      f.section = "The samples";
      f.svg = response.svg();
      out.push_back(std::move(f));
    }
  }
  return out;
}

}  // namespace

int write_report(Connection& connection, const ReportArgs& args, std::ostream& out,
                 std::ostream& err) {
  std::vector<report::RunSteady> runs;
  std::vector<report::ScaledPair> scaled;  // from scaling studies
  report::ReportContext context;
  context.title = args.title;
  context.generated = now_text();
  std::set<std::string> windows;
  std::vector<std::pair<report::RunKey, double>> windows_of;  // each run and its window's start
  int pending = 0;
  int min_rows = std::numeric_limits<int>::max(), max_rows = 0;
  std::set<std::string> seen;
  for (const std::string& id : args.studies) {
    if (!seen.insert(id).second) continue;  // a study named twice counts once
    // The stored study has every default filled in (study/study_runs.hpp, with_defaults).
    const v1::StudyRecord record = fetch_study(connection, id);
    const v1::GetResultsResponse results = fetch_results(connection, id);
    const v1::Study& study = record.study();
    if (study.has_scaling()) {
      // A scaling study: its runs are compared with their prototypes, not drawn against S.
      ScalingRuns scaling = scaling_runs(connection, record, results, args.steady_only);
      context.studies.push_back(id + " \"" + study.name() +
                                "\" (scaling methods): " + std::to_string(scaling.pairs.size()) +
                                " scaled runs beside their prototypes" +
                                (scaling.unpaired ? ", " + std::to_string(scaling.unpaired) +
                                                        " left out (their prototype has no result)"
                                                  : std::string()) +
                                ", " + std::to_string(results.pending_size()) +
                                " runs without a result");
      context.settings.push_back(settings_line(record));
      pending += results.pending_size();
      for (report::ScaledPair& p : scaling.pairs)
        scaled.push_back(std::move(p));
      continue;
    }
    if (study.case_() != v1::Study::A && study.case_() != v1::Study::B)
      throw ClientError(kExitBadRequest, "study " + id + " is of case " + case_name(study.case_()) +
                                             ": the report compares cases A and B");
    context.studies.push_back(
        id + " \"" + study.name() + "\": " + std::to_string(results.results_size()) +
        " runs with a result, " + std::to_string(results.pending_size()) + " without");
    context.settings.push_back(settings_line(record));
    pending += results.pending_size();
    for (const v1::RunResult& r : results.results()) {
      report::RunSteady run;
      // The study's case: a case-B study's S = 0 run is case A's run (study/study_runs.hpp).
      run.shape_case = study.case_() == v1::Study::A ? ShapeCase::A : ShapeCase::B;
      run.size_span = r.size_span();
      run.seed = r.seed();
      run.run_id = r.run_id();
      run.solid_fraction = mean_std(r.solid_fraction());
      run.q_over_p = mean_std(r.q_over_p());
      run.coordination = mean_std(r.coordination());
      run.floating_fraction = mean_std(r.floating_fraction());
      runs.push_back(run);
      windows_of.push_back({run, r.from_strain()});
      windows.insert("steady window: from strain " + fixed(r.from_strain(), 3) +
                     " to the end of the shear (its last 20 %)");
      min_rows = std::min(min_rows, r.rows());
      max_rows = std::max(max_rows, r.rows());
    }
  }
  for (const std::string& w : windows)
    context.settings.push_back(w);
  if (!runs.empty())
    context.settings.push_back(
        "rows of the time series in a run's window: " + std::to_string(min_rows) +
        (max_rows > min_rows ? " to " + std::to_string(max_rows) : std::string()));
  if (pending > 0)
    err << pending
        << (pending == 1 ? " run has no result (queued, running, failed or cancelled) and is"
                         : " runs have no result (queued, running, failed or cancelled) and are")
        << " left out of the report\n";

  if (runs.empty() && scaled.empty())
    throw ClientError(kExitBadRequest, "the studies have no run with a result to report");
  std::vector<report::Figure> figures;
  try {
    if (!runs.empty()) figures = report::steady_figures(runs);
    if (!runs.empty() && !args.steady_only) {
      // Each run's window analysed by the server; a run named by two studies once.
      std::vector<report::RunMicro> micro;
      std::set<std::string> fetched;
      for (const auto& [key, from] : windows_of) {
        if (!fetched.insert(key.run_id).second) continue;
        micro.push_back(fetch_run_micro(connection, key, from));
        spdlog::info("report: analysed the steady window of run {} ({} of {})", key.run_id,
                     micro.size(), windows_of.size());
      }
      for (report::Figure& f : report::microstructure_figures(micro))
        figures.push_back(std::move(f));
      for (report::Figure& f : sample_pictures(connection, runs))
        figures.push_back(std::move(f));
    }
    if (!scaled.empty())
      for (report::Figure& f : report::scaling_figures(scaled))
        figures.push_back(std::move(f));
  } catch (const std::invalid_argument& e) {
    throw ClientError(kExitBadRequest, e.what());
  }
  const fs::path dir(args.out);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw ClientError(kExitFailure, "cannot create " + dir.string() + ": " + ec.message());
  std::size_t files = 0;
  for (const report::Figure& f : figures) {
    if (!f.svg.empty()) {
      write_output_file(dir / (f.id + ".svg"), f.svg);
      ++files;
    }
    if (!f.csv.empty()) {
      write_output_file(dir / (f.id + ".csv"), f.csv);
      ++files;
    }
  }
  std::string html;
  try {
    html = report::report_html(context, figures);
  } catch (const std::invalid_argument& e) {
    // A title or a study name that HTML cannot carry (not UTF-8, a control character).
    throw ClientError(kExitBadRequest,
                      "the report's title or a study's name: " + std::string(e.what()));
  }
  write_output_file(dir / "report.html", html);

  Table table({{"FIGURE"}, {"THE PAPER"}, {"THESE RUNS"}, {"WHY"}});
  for (const report::Figure& f : figures)
    for (const report::TrendCheck& t : f.trends)
      table.add_row({f.id, t.claim, report::to_string(t.verdict), t.detail});
  out << table.render() << "wrote " << (dir / "report.html").string() << " and " << files
      << " figure files\n"
      << std::flush;
  return 0;
}

void register_report_command(CLI::App& app, Commands& commands) {
  auto args = std::make_shared<ReportArgs>();
  CLI::App* sub = app.add_subcommand(
      "report",
      "Figures of the studies' steady states and microstructure, checked against the paper");
  sub->add_option("STUDY", args->studies, "Studies (st-...), e.g. the ids campaign printed")
      ->required();
  sub->add_option("--out", args->out, "Folder for report.html and each figure's SVG and CSV")
      ->required();
  sub->add_option("--title", args->title, "Title of the report");
  sub->add_flag("--steady-only", args->steady_only,
                "Only the figures of the steady state against S (no window analyses, no "
                "pictures: one call per study instead of several per run)");
  commands.push_back({sub, [args](Connection& c, std::ostream& out, std::ostream& err) {
                        return write_report(c, *args, out, err);
                      }});
}

}  // namespace granular::client
