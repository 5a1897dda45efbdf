// A scaling-method study through the whole service: submitted, its prototype and five scaled
// samples run by two `granular-worker serve` processes under their own names, and
// `granular report` comparing each scaled sample with its prototype (report/scaling_figures.hpp)
// from the values the server stores.
#include <gtest/gtest.h>

#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "tests/integration/support/harness.hpp"
#include "tests/support/csv_rows.hpp"

namespace granular::integration {
namespace {

using json = nlohmann::json;

class ScalingStudyTest : public ServiceTest {};

using granular::testing::csv_rows;

TEST_F(ScalingStudyTest, ScaledSamplesRunBesideTheirPrototypeAndTheReportComparesThem) {
  ASSERT_NO_FATAL_FAILURE(start_server());
  start_worker("w1");
  start_worker("w2");
  const fs::path file =
      write_study("scaling", R"({"name": "scaling", "case": "A", "sizeSpans": [0.5], "lambdaMin": 1,
        "lambdaMax": 2, "particles": 60, "inertialNumber": 0.02, "targetStrain": 0.05,
        "output": {"outputEveryStrain": 0.005, "checkpointEveryStrain": 1},
        "scaling": {"cut": 0.8}})");
  const CliResult submitted = cli({"submit", file.string(), "--json"});
  ASSERT_EQ(submitted.exit_code, 0) << submitted.err;
  const std::string study_id = json::parse(submitted.out)["study"]["id"];

  const std::vector<std::string> names = {
      "A-S0.500-seed1",
      "A-S0.500-seed1-scalping-kept",
      "A-S0.500-seed1-scalping-redrawn",
      "A-S0.500-seed1-replacement-kept",
      "A-S0.500-seed1-replacement-redrawn",
      "A-S0.500-seed1-parallel",
  };
  const std::vector<v1::RunRecord> runs = list_runs(study_id);
  ASSERT_EQ(runs.size(), names.size());
  for (std::size_t i = 0; i < names.size(); ++i)
    EXPECT_EQ(runs[i].name(), names[i]);
  EXPECT_EQ(get_study(study_id).study().scaling().cut(), 0.8);

  const CliResult watched = cli({"watch", study_id}, 300s);
  ASSERT_EQ(watched.exit_code, 0) << watched.err;

  const v1::GetResultsResponse served = results(study_id);
  ASSERT_EQ(served.results_size(), 6);
  std::map<std::string, const v1::RunResult*> by_name;
  for (const v1::RunResult& r : served.results())
    by_name[r.name()] = &r;
  ASSERT_EQ(by_name.size(), 6u);

  // The archive of a scaled run carries its own name.
  const std::string parallel_id = by_name.at("A-S0.500-seed1-parallel")->run_id();
  const auto archive = query_db(server().db_path(), "SELECT path FROM artifacts WHERE run_id = '" +
                                                        parallel_id + "' AND kind = 'archive'");
  ASSERT_EQ(archive.size(), 1u);
  Process analyze("analyze", {GRANULAR_WORKER_BIN, "analyze", archive[0][0], "--what", "fabric"},
                  dir());
  ASSERT_EQ(analyze.wait_exit(60s).value_or(-1), 0) << read_text(analyze.stderr_path());
  EXPECT_NE(read_text(analyze.stdout_path()).find("A-S0.500-seed1-parallel-strain"),
            std::string::npos)
      << read_text(analyze.stdout_path()).substr(0, 400);

  const fs::path report = dir() / "report";
  const CliResult reported = cli({"report", study_id, "--out", report.string()});
  ASSERT_EQ(reported.exit_code, 0) << reported.err;
  const std::string html = read_text(report / "report.html");
  EXPECT_NE(html.find("Scaling methods"), std::string::npos);
  EXPECT_NE(html.find("<table class=\"data\">"), std::string::npos);
  // One seed: the bars are the runs' fluctuation in time, and no verdict is given.
  const std::size_t at = reported.out.find("parallel gradation: q/p as the prototype's");
  ASSERT_NE(at, std::string::npos) << reported.out;
  const std::string line = reported.out.substr(at, reported.out.find('\n', at) - at);
  EXPECT_NE(line.find("not resolved"), std::string::npos) << line;
  for (const char* id : {"scaling_q_over_p", "scaling_solid_fraction", "scaling_coordination",
                         "scaling_floating_fraction", "scaling_a_branch", "scaling_a_radial",
                         "scaling_a_orthoradial", "scaling_a_length"}) {
    EXPECT_NE(read_text(report / (std::string(id) + ".svg")).find("class=\"marker\""),
              std::string::npos)
        << id;
    EXPECT_EQ(csv_rows(read_text(report / (std::string(id) + ".csv"))).size(), 6u) << id;
  }
  // The steady figures are not drawn for a scaling study alone.
  EXPECT_FALSE(fs::exists(report / "q_over_p.svg"));
  EXPECT_FALSE(fs::exists(report / "scaling_errors.svg"));

  // One seed: each point is the scaled run's q/p minus the prototype's, to the bit.
  const double prototype = by_name.at(names[0])->q_over_p().mean();
  const auto points = csv_rows(read_text(report / "scaling_q_over_p.csv"));
  ASSERT_EQ(points[0], (std::vector<std::string>{"prototype", "method", "runs", "mean", "error"}));
  for (std::size_t k = 1; k < points.size(); ++k) {
    ASSERT_EQ(points[k].size(), 5u);
    EXPECT_EQ(points[k][0], "A-S0.500");
    const int method = std::stoi(points[k][1]);
    ASSERT_GE(method, 1);
    ASSERT_LE(method, 5);
    EXPECT_EQ(std::stod(points[k][3]),
              by_name.at(names[static_cast<std::size_t>(method)])->q_over_p().mean() - prototype)
        << names[static_cast<std::size_t>(method)];
  }
  // The table: 5 methods x 8 quantities, the prototype's value beside each difference.
  const auto table = csv_rows(read_text(report / "scaling_errors.csv"));
  ASSERT_EQ(table.size(), 1u + 5u * 8u);
  int checked = 0;
  for (const auto& row : table)
    if (row.size() > 6 && row[4] == "solid_fraction" && row[3] == "scalping-kept") {
      EXPECT_EQ(row[0], study_id);
      EXPECT_EQ(std::stod(row[6]), by_name.at(names[0])->solid_fraction().mean());
      EXPECT_EQ(std::stod(row[7]), by_name.at(names[1])->solid_fraction().mean() -
                                       by_name.at(names[0])->solid_fraction().mean());
      ++checked;
    }
  EXPECT_EQ(checked, 1);

  // The campaign preset: two scaling studies, once.
  const CliResult campaign = cli({"campaign", "scaling", "--json"});
  ASSERT_EQ(campaign.exit_code, 0) << campaign.err;
  const json answer = json::parse(campaign.out);
  ASSERT_EQ(answer.size(), 2u) << campaign.out;
  EXPECT_EQ(answer[0]["runs"].get<int>(), 6);
  EXPECT_EQ(static_cast<int>(list_runs(answer[0]["id"]).size()), 6);
  const CliResult again = cli({"campaign", "scaling"});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.out.find("0 of 2 studies new"), std::string::npos) << again.out;
  const CliResult bad = cli({"campaign", "scaling", "--cut", "0.3", "--dry-run"});
  EXPECT_EQ(bad.exit_code, 2) << bad.out;
  EXPECT_NE(bad.err.find("scaling.cut"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("0.3"), std::string::npos) << bad.err;
  // Cancelled, so that the workers do not start the campaign's runs.
  for (const json& s : answer)
    EXPECT_EQ(cli({"cancel", s["id"].get<std::string>()}).exit_code, 0);
}

}  // namespace
}  // namespace granular::integration
