// `granular campaign paper` against a real server (no workers: the runs stay queued): the
// campaign's studies are created once, a second call creates nothing and names the same
// studies, and case B's run at S = 0 waits for case A's instead of being computed again.
#include <gtest/gtest.h>

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "study/paper_campaign.hpp"
#include "tests/integration/support/harness.hpp"

namespace granular::integration {
namespace {

class CampaignTest : public ServiceTest {};

TEST_F(CampaignTest, PaperCampaignIsSubmittedOnceAndSharesTheZeroSpanRun) {
  ASSERT_NO_FATAL_FAILURE(start_server());
  const std::vector<v1::Study> expected = paper_campaign({CampaignScale::Reduced, 2});

  const CliResult first =
      cli({"campaign", "paper", "--scale", "reduced", "--seeds", "2", "--json"});
  ASSERT_EQ(first.exit_code, 0) << first.err;
  const nlohmann::json answer = nlohmann::json::parse(first.out);
  ASSERT_EQ(answer.size(), expected.size()) << first.out;
  std::vector<std::string> ids;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_FALSE(answer[i]["existed"].get<bool>()) << answer[i];
    const std::string id = answer[i]["id"].get<std::string>();
    ids.push_back(id);
    // The stored study is the campaign's, field by field.
    const v1::StudyRecord record = get_study(id);
    EXPECT_EQ(record.study().name(), expected[i].name());
    EXPECT_EQ(record.study().particles(), expected[i].particles());
    EXPECT_EQ(record.study().size_spans_size(), expected[i].size_spans_size());
    EXPECT_EQ(record.study().inertial_number(), 1e-2);
    EXPECT_EQ(answer[i]["runs"].get<int>(), expected[i].size_spans_size() * 2);
    EXPECT_EQ(static_cast<int>(list_runs(id).size()), expected[i].size_spans_size() * 2);
  }

  // Case B's S = 0 runs are case A's: they wait for them (reused_from), one computation each.
  std::map<std::string, std::string> case_a_zero;  // params hash -> run id
  for (std::size_t i = 0; i < expected.size(); ++i)
    for (const v1::RunRecord& run : list_runs(ids[i]))
      if (expected[i].case_() == v1::Study::A && run.size_span() == 0.0)
        case_a_zero[run.params_hash()] = run.id();
  ASSERT_EQ(case_a_zero.size(), 2u);  // two seeds
  int shared = 0;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    if (expected[i].case_() != v1::Study::B) continue;
    for (const v1::RunRecord& run : list_runs(ids[i])) {
      if (run.size_span() != 0.0) {
        EXPECT_EQ(case_a_zero.count(run.params_hash()), 0u) << run.name();
        continue;
      }
      ASSERT_EQ(case_a_zero.count(run.params_hash()), 1u) << run.name();
      EXPECT_EQ(run.reused_from(), case_a_zero.at(run.params_hash())) << run.name();
      ++shared;
    }
  }
  EXPECT_EQ(shared, 2);

  // Again, as a table: nothing new, the same studies.
  const CliResult again = cli({"campaign", "paper", "--seeds", "2"});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  for (const std::string& id : ids)
    EXPECT_NE(again.out.find(id), std::string::npos) << again.out;
  EXPECT_NE(again.out.find("0 of " + std::to_string(expected.size()) + " studies new"),
            std::string::npos)
      << again.out;
  EXPECT_EQ(query_db(server().db_path(), "SELECT count(*) FROM studies")[0][0],
            std::to_string(expected.size()));

  // A bad seed count is refused before anything is sent, and a dry run sends nothing.
  const CliResult bad = cli({"campaign", "paper", "--seeds", "0"});
  EXPECT_EQ(bad.exit_code, 2) << bad.out << bad.err;
  const CliResult dry = cli({"campaign", "paper", "--scale", "full", "--dry-run"});
  EXPECT_EQ(dry.exit_code, 0) << dry.err;
  EXPECT_NE(dry.out.find("10000"), std::string::npos) << dry.out;
  EXPECT_EQ(query_db(server().db_path(), "SELECT count(*) FROM studies")[0][0],
            std::to_string(expected.size()));
  // A dry run reads no token: one that is missing stops a real submission, not a dry run.
  const fs::path missing = dir() / "no-such-token";
  const CliResult offline =
      cli({"--token-file", missing.string(), "campaign", "paper", "--dry-run"});
  EXPECT_EQ(offline.exit_code, 0) << offline.err;
  const CliResult online = cli({"--token-file", missing.string(), "campaign", "paper"});
  EXPECT_EQ(online.exit_code, 2) << online.err;
  EXPECT_NE(online.err.find("no-such-token"), std::string::npos) << online.err;
}

}  // namespace
}  // namespace granular::integration
