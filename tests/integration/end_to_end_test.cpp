// The whole service on 127.0.0.1: granular-server, two `granular-worker serve` processes and the
// granular CLI, with a real SQLite store and real HDF5 archives in a temporary folder.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tests/integration/support/harness.hpp"

namespace granular::integration {
namespace {

using json = nlohmann::json;

bool finite_positive(const json& v) {
  return v.is_number() && std::isfinite(v.get<double>()) && v.get<double>() > 0.0;
}

// True when the HDF5 file opens and has the group or dataset `path`.
bool h5_has(const fs::path& file, const char* path) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return false;
  bool ok = true;
  // Each level in turn: H5Lexists needs the parents to exist.
  std::string at;
  std::istringstream parts(std::string(path).substr(1));
  for (std::string part; ok && std::getline(parts, part, '/');) {
    at += "/" + part;
    ok = H5Lexists(f, at.c_str(), H5P_DEFAULT) > 0;
  }
  H5Fclose(f);
  return ok;
}

class EndToEndTest : public ServiceTest {};

TEST_F(EndToEndTest, TinyStudyRunsThroughTheCli) {
  ASSERT_NO_FATAL_FAILURE(start_server());
  start_worker("w1");
  start_worker("w2");
  const fs::path file = write_study("tiny", tiny_study("tiny"));

  const CliResult submitted = cli({"submit", file.string(), "--json"});
  ASSERT_EQ(submitted.exit_code, 0) << submitted.err;
  const json response = json::parse(submitted.out);
  const std::string study_id = response["study"]["id"];
  ASSERT_EQ(response["runs"].size(), 2u) << submitted.out;
  EXPECT_FALSE(response["existed"].get<bool>());

  const CliResult watched = cli({"watch", study_id}, 300s);
  EXPECT_EQ(watched.exit_code, 0) << watched.err;
  EXPECT_NE(watched.err.find("SUCCEEDED"), std::string::npos) << watched.err;

  const CliResult results = cli({"results", study_id, "--json"});
  ASSERT_EQ(results.exit_code, 0) << results.err;
  const json table = json::parse(results.out);
  ASSERT_EQ(table["results"].size(), 2u) << results.out;
  EXPECT_TRUE(table["pending"].empty()) << results.out;
  std::vector<std::string> run_ids;
  for (const json& r : table["results"]) {
    run_ids.push_back(r["runId"]);
    EXPECT_TRUE(finite_positive(r["qOverP"]["mean"])) << r.dump();
    EXPECT_TRUE(finite_positive(r["p"]["mean"])) << r.dump();
    const double nu = r["solidFraction"]["mean"];
    EXPECT_GT(nu, 0.5) << r.dump();
    EXPECT_LT(nu, 1.0) << r.dump();
    EXPECT_GT(r["rows"].get<int>(), 0) << r.dump();
  }
  // The results come in study order: S = 0, then S = 0.5.
  EXPECT_EQ(table["results"][0]["sizeSpan"].get<double>(), 0.0);
  EXPECT_EQ(table["results"][1]["sizeSpan"].get<double>(), 0.5);

  // The report of the study: every figure's files, and the CSV holds the served values.
  {
    const fs::path report = dir() / "report";
    const CliResult reported = cli({"report", study_id, "--out", report.string()});
    ASSERT_EQ(reported.exit_code, 0) << reported.err;
    EXPECT_NE(reported.out.find("case A: q/p decreases with S"), std::string::npos) << reported.out;
    EXPECT_NE(read_text(report / "report.html").find("<svg"), std::string::npos);
    for (const char* id : {"solid_fraction", "q_over_p", "coordination", "floating_fraction"}) {
      EXPECT_NE(read_text(report / (std::string(id) + ".svg")).find("class=\"marker\""),
                std::string::npos)
          << id;
      EXPECT_FALSE(read_text(report / (std::string(id) + ".csv")).empty()) << id;
    }
    std::istringstream csv(read_text(report / "q_over_p.csv"));
    std::string line;
    std::getline(csv, line);  // the header
    for (std::size_t i = 0; i < 2; ++i) {
      ASSERT_TRUE(std::getline(csv, line)) << read_text(report / "q_over_p.csv");
      // case,size_span,runs,mean,error: one seed, so the mean is the run's, to the last bit.
      std::vector<std::string> cells;
      std::istringstream row(line);
      for (std::string cell; std::getline(row, cell, ',');)
        cells.push_back(cell);
      ASSERT_EQ(cells.size(), 5u) << line;
      EXPECT_EQ(std::stod(cells[3]), table["results"][i]["qOverP"]["mean"].get<double>()) << line;
    }
    // The microstructure figures (case A only: the study has no case B) and the pictures of the
    // samples at the spans nearest 0, 0.4, 0.7 and 0.8 (here 0 and 0.5).
    for (const char* id :
         {"coordination_by_class_A", "floating_by_class_A", "anisotropies_A", "directions_A",
          "q_over_p_predictions", "class_strength_A", "orientation", "orientation_strain_A",
          "polar_branches_A", "polar_orthoradial_force_A"}) {
      EXPECT_NE(read_text(report / (std::string(id) + ".svg")).find("<svg"), std::string::npos)
          << id;
      EXPECT_FALSE(read_text(report / (std::string(id) + ".csv")).empty()) << id;
    }
    EXPECT_FALSE(fs::exists(report / "coordination_by_class_B.svg"));
    for (const char* id : {"sample_A_S0.00", "sample_A_S0.50"})
      EXPECT_NE(read_text(report / (std::string(id) + ".svg")).find("<svg"), std::string::npos)
          << id;
    // a_B at S = 0.5 is the mean over the run's window that the server's analysis gives.
    const json& run = table["results"][1];
    std::ostringstream from;
    from.precision(17);
    from << run["fromStrain"].get<double>();
    const CliResult window = cli({"query", run["runId"], "--from-strain", from.str()});
    ASSERT_EQ(window.exit_code, 0) << window.err;
    EXPECT_NE(window.err.find("a window of"), std::string::npos) << window.err;
    const json w = json::parse(window.out);
    EXPECT_GE(w["frames"].get<int>(), 1) << window.out.substr(0, 400);
    ASSERT_GE(w["classes"].size(), 1u) << w["classes"].dump();  // disks: one class
    bool found = false;
    std::istringstream anisotropies(read_text(report / "anisotropies_A.csv"));
    for (std::string row; std::getline(anisotropies, row);) {
      std::vector<std::string> cells;  // quantity,size_span,runs,mean,error
      std::istringstream in(row);
      for (std::string cell; std::getline(in, cell, ',');)
        cells.push_back(cell);
      if (cells.size() == 5 && cells[0] == "a_B" && cells[1] == "0.500") {
        found = true;
        EXPECT_EQ(cells[2], "1") << row;
        EXPECT_EQ(std::stod(cells[3]), w["scalars"]["moments.a_B"]["mean"].get<double>()) << row;
      }
    }
    EXPECT_TRUE(found) << read_text(report / "anisotropies_A.csv");
    // A window past the last frame is not found; a frame and a window at once are refused.
    const CliResult past = cli({"query", run["runId"], "--from-strain", "99"});
    EXPECT_NE(past.exit_code, 0);
    EXPECT_NE(past.err.find("no frame at strain"), std::string::npos) << past.err;
    EXPECT_NE(cli({"query", run["runId"], "--from-strain", "0", "--index", "0"}).exit_code, 0);
    v1::QueryFrameRequest both;
    both.set_run_id(run["runId"].get<std::string>());
    both.set_from_strain(0.0);
    both.mutable_frame()->set_index(0);
    v1::QueryFrameResponse answer;
    const grpc::Status refused =
        server().studies()->QueryFrame(call_context().get(), both, &answer);
    EXPECT_EQ(refused.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << refused.error_message();
    EXPECT_NE(refused.error_message().find("from_strain"), std::string::npos)
        << refused.error_message();
    // max_frames takes that many of the window's frames, the first and the last among them.
    v1::QueryFrameRequest sampled;
    sampled.set_run_id(run["runId"].get<std::string>());
    sampled.set_from_strain(0.0);
    sampled.set_what("stress");
    v1::QueryFrameResponse all, two;
    ASSERT_TRUE(server().studies()->QueryFrame(call_context().get(), sampled, &all).ok());
    ASSERT_GE(all.window_frames(), 3) << all.ShortDebugString().substr(0, 300);
    sampled.set_max_frames(2);
    ASSERT_TRUE(server().studies()->QueryFrame(call_context().get(), sampled, &two).ok());
    EXPECT_EQ(two.window_frames(), 2);
    EXPECT_EQ(two.frame_index(), all.frame_index());
    const json two_json = json::parse(two.analysis_json());
    EXPECT_EQ(two_json["strain_to"].get<double>(),
              json::parse(all.analysis_json())["strain_to"].get<double>());
    sampled.set_max_frames(201);
    EXPECT_EQ(server().studies()->QueryFrame(call_context().get(), sampled, &two).error_code(),
              grpc::StatusCode::INVALID_ARGUMENT);
    sampled.set_max_frames(0);
    sampled.set_class_width(0.001);
    EXPECT_EQ(server().studies()->QueryFrame(call_context().get(), sampled, &two).error_code(),
              grpc::StatusCode::INVALID_ARGUMENT);
  }

  // The service's numbers are those of the same study run without it: the runs are
  // deterministic, so the steady state of `granular-worker run` must match to the last bit,
  // whichever worker ran which run and however the leases went.
  Process standalone(
      "standalone",
      {GRANULAR_WORKER_BIN, "run", file.string(), "--out", (dir() / "standalone").string()}, dir());
  ASSERT_EQ(standalone.wait_exit(300s).value_or(-1), 0) << read_text(standalone.stderr_path());
  const json alone = json::parse(read_text(standalone.stdout_path()));
  ASSERT_EQ(alone["runs"].size(), 2u) << alone.dump();
  for (std::size_t i = 0; i < 2; ++i) {
    const json& served = table["results"][i];
    const json& steady = alone["runs"][i]["steady_state"];
    EXPECT_EQ(alone["runs"][i]["size_span"].get<double>(), served["sizeSpan"].get<double>());
    EXPECT_EQ(steady["q_over_p"]["mean"].get<double>(), served["qOverP"]["mean"].get<double>());
    EXPECT_EQ(steady["solid_fraction"]["mean"].get<double>(),
              served["solidFraction"]["mean"].get<double>());
    EXPECT_EQ(steady["p"]["mean"].get<double>(), served["p"]["mean"].get<double>());
  }

  for (const std::string& run : run_ids) {
    SCOPED_TRACE(run);
    // Where the store says the archive is, under DATA/artifacts.
    const auto recorded =
        query_db(server().db_path(),
                 "SELECT path FROM artifacts WHERE run_id = '" + run + "' AND kind = 'archive'");
    ASSERT_EQ(recorded.size(), 1u);
    const fs::path archive = recorded[0][0];
    EXPECT_EQ(archive.string().rfind((server().data() / "artifacts" / run).string(), 0), 0u)
        << archive;
    ASSERT_TRUE(fs::exists(archive)) << archive;
    EXPECT_TRUE(h5_has(archive, "/particles/grains")) << archive;

    const CliResult fabric = cli({"query", run, "--what", "fabric"});
    ASSERT_EQ(fabric.exit_code, 0) << fabric.err;
    const json analysis = json::parse(fabric.out);
    ASSERT_TRUE(analysis.contains("fabric")) << fabric.out;
    const json& moments = analysis["fabric"]["moments"];
    for (const char* key : {"branch", "radial_force", "orthoradial_force", "length"}) {
      ASSERT_TRUE(moments.contains(key)) << key << " missing in " << moments.dump();
      EXPECT_TRUE(moments[key]["a"].is_number()) << key << ": " << moments[key].dump();
    }
    // a_B from the last frame, in [0, 1] for a physical contact network.
    const double a_b = moments["branch"]["a"];
    EXPECT_GE(a_b, 0.0);
    EXPECT_LE(a_b, 1.0);

    // The same archive analysed without the server: granular-worker analyze reads it and
    // finds the same last frame the server's query did.
    Process local("analyze-" + run,
                  {GRANULAR_WORKER_BIN, "analyze", archive.string(), "--what", "fabric"}, dir());
    ASSERT_EQ(local.wait_exit(60s).value_or(-1), 0) << read_text(local.stderr_path());
    const json offline = json::parse(read_text(local.stdout_path()));
    ASSERT_EQ(offline["frames"].size(), 1u) << offline.dump();
    EXPECT_EQ(offline["frames"][0]["analysis"]["fabric"]["moments"]["branch"]["a"].get<double>(),
              a_b);

    const CliResult picture = cli({"picture", run});
    ASSERT_EQ(picture.exit_code, 0) << picture.err;
    EXPECT_TRUE(picture.out.rfind("<svg", 0) == 0 || picture.out.rfind("<?xml", 0) == 0)
        << picture.out.substr(0, 200);
    EXPECT_NE(picture.out.find("</svg>"), std::string::npos);

    const CliResult series = cli({"series", run, "--csv"});
    ASSERT_EQ(series.exit_code, 0) << series.err;
    std::istringstream lines(series.out);
    std::string header;
    std::getline(lines, header);
    EXPECT_EQ(header.rfind("step,strain", 0), 0u) << header;
    int rows = 0;
    double last_strain = -1.0;
    for (std::string line; std::getline(lines, line);) {
      ++rows;
      const double strain = std::stod(line.substr(line.find(',') + 1));
      EXPECT_GT(strain, last_strain) << line;
      last_strain = strain;
    }
    // target 0.05 every 0.005: about ten rows.
    EXPECT_GE(rows, 9) << series.out;
    EXPECT_NEAR(last_strain, 0.05, 0.006);
  }
}

// WatchStudy, read through the stub: progress events with growing strain, one final event at
// the end, then the stream closes with OK.
TEST_F(EndToEndTest, WatchStreamsGrowingProgressAndEndsWithAFinalEvent) {
  ASSERT_NO_FATAL_FAILURE(start_server());
  start_worker("w1");
  const v1::SubmitStudyResponse submitted = submit(tiny_study("watched", "[0.0]", 0.1), "w-1");
  ASSERT_EQ(submitted.runs_size(), 1);
  const std::string run_id = submitted.runs(0).id();

  auto stub = server().studies();
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + 300s);
  v1::WatchStudyRequest req;
  req.set_id(submitted.study().id());
  auto reader = stub->WatchStudy(&ctx, req);
  std::vector<v1::StudyEvent> events;
  for (v1::StudyEvent e; reader->Read(&e);)
    events.push_back(e);
  const grpc::Status status = reader->Finish();
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_GE(events.size(), 3u);

  double last = -1.0;
  bool shearing = false;
  for (std::size_t i = 0; i < events.size(); ++i) {
    const v1::StudyEvent& e = events[i];
    SCOPED_TRACE("event " + std::to_string(i) + ": " + e.ShortDebugString());
    EXPECT_EQ(e.final(), i + 1 == events.size());
    ASSERT_EQ(e.runs_size(), 1);
    const v1::RunProgress& p = e.runs(0);
    EXPECT_EQ(p.run_id(), run_id);
    EXPECT_DOUBLE_EQ(p.target_strain(), 0.1);
    EXPECT_GE(p.strain(), last);
    last = p.strain();
    if (p.phase() == "shearing" && p.strain() > 0.0 && p.strain() < 0.1) {
      shearing = true;
      EXPECT_EQ(p.worker(), "w1");
      EXPECT_GT(p.steps_per_second(), 0.0);
    }
  }
  EXPECT_TRUE(shearing) << "no event showed the run part-way through its shear";
  const v1::StudyEvent& final = events.back();
  EXPECT_EQ(final.study().state(), v1::RUN_STATE_SUCCEEDED);
  EXPECT_EQ(final.runs(0).state(), v1::RUN_STATE_SUCCEEDED);
  EXPECT_DOUBLE_EQ(final.runs(0).strain(), 0.1);
  EXPECT_EQ(final.study().counts().succeeded(), 1);
}

}  // namespace
}  // namespace granular::integration
