// `granular campaign paper` and `granular campaign scaling`: the paper's campaign and its
// scaling-method study (study/paper_campaign.hpp) submitted as studies, each with a request id
// derived from its own text, so that a second call creates nothing new and prints the same study
// ids (docs/client.md).
#pragma once

#include <CLI/CLI.hpp>
#include <iosfwd>
#include <string>

#include "client/command.hpp"
#include "client/connection.hpp"
#include "study/paper_campaign.hpp"

namespace granular::client {

enum class CampaignPreset : unsigned char { Paper, Scaling };

struct CampaignArgs {
  CampaignPreset preset = CampaignPreset::Paper;
  CampaignOptions options;
  bool dry_run = false;  // print the studies, submit nothing
  bool json = false;
};

// "campaign-" and the first 32 hex digits of the SHA-256 of the study's JSON text: the same
// study, the same id, on every call.
std::string campaign_request_id(const std::string& study_json);

int submit_campaign(Connection& connection, const CampaignArgs& args, std::ostream& out,
                    std::ostream& err);

void register_campaign_command(CLI::App& app, Commands& commands);

}  // namespace granular::client
