// What the client writes and sends for the campaign and the report: request ids that are the
// same for the same study text and differ for another, and files written whole or not at all.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "client/campaign_command.hpp"
#include "client/output_file.hpp"
#include "client/rpc_error.hpp"
#include "study/paper_campaign.hpp"
#include "study/study_json.hpp"

namespace granular::client {
namespace {

namespace fs = std::filesystem;

TEST(CampaignRequestId, SameTextSameIdAnotherTextAnother) {
  const auto reduced = paper_campaign({CampaignScale::Reduced, 1});
  const auto reduced_again = paper_campaign({CampaignScale::Reduced, 1});
  const auto two_seeds = paper_campaign({CampaignScale::Reduced, 2});
  ASSERT_EQ(reduced.size(), two_seeds.size());
  for (std::size_t i = 0; i < reduced.size(); ++i) {
    const std::string id = campaign_request_id(study_to_json(reduced[i]));
    EXPECT_EQ(id.rfind("campaign-", 0), 0u) << id;
    EXPECT_EQ(id.size(), 9u + 32u) << id;
    EXPECT_EQ(id, campaign_request_id(study_to_json(reduced_again[i])));
    EXPECT_NE(id, campaign_request_id(study_to_json(two_seeds[i])));  // another campaign
    for (std::size_t j = 0; j < i; ++j)
      EXPECT_NE(id, campaign_request_id(study_to_json(reduced[j])));
  }
}

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(OutputFile, WritesWholeAndLeavesNoTemporary) {
  const fs::path dir = fs::temp_directory_path() / ("granular-output-" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path file = dir / "figure.svg";
  write_output_file(file, "first");
  write_output_file(file, std::string("second\0with a zero byte", 23));
  EXPECT_EQ(read(file), std::string("second\0with a zero byte", 23));
  EXPECT_FALSE(fs::exists(dir / "figure.svg.tmp"));
  // A folder that does not exist: refused with the path, exit 1, nothing left behind.
  try {
    write_output_file(dir / "missing" / "x.csv", "data");
    ADD_FAILURE() << "a file in a missing folder was written";
  } catch (const ClientError& e) {
    EXPECT_EQ(e.exit_code(), kExitFailure);
    EXPECT_NE(std::string(e.what()).find("missing"), std::string::npos) << e.what();
  }
  // A name taken by a folder: the rename fails, and the temporary is removed.
  fs::create_directories(dir / "taken" / "inside");
  EXPECT_THROW(write_output_file(dir / "taken", "data"), ClientError);
  EXPECT_FALSE(fs::exists(dir / "taken.tmp"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace granular::client
