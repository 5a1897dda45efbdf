#include "client/campaign_command.hpp"

#include <memory>
#include <nlohmann/json.hpp>
#include <ostream>
#include <stdexcept>

#include "client/rpc_error.hpp"
#include "client/table.hpp"
#include "study/sha256.hpp"
#include "study/study_json.hpp"
#include "study/study_runs.hpp"

namespace granular::client {

namespace v1 = granular::v1;
using json = nlohmann::ordered_json;

namespace {

std::string spans_text(const v1::Study& study) {
  std::string text;
  for (const double s : study.size_spans()) {
    if (!text.empty()) text += ' ';
    text += fixed(s, 1);
  }
  return text;
}

}  // namespace

std::string campaign_request_id(const std::string& study_json) {
  return "campaign-" + sha256_hex(study_json).substr(0, 32);
}

int submit_campaign(Connection& connection, const CampaignArgs& args, std::ostream& out,
                    std::ostream&) {
  std::vector<v1::Study> studies;
  try {
    studies = args.preset == CampaignPreset::Scaling ? scaling_campaign(args.options)
                                                     : paper_campaign(args.options);
  } catch (const std::invalid_argument& e) {
    throw ClientError(kExitBadRequest, e.what());
  }
  json answer = json::array();
  Table table(
      {{"STUDY"}, {"NAME"}, {"S"}, {"GRAINS", Align::Right}, {"RUNS", Align::Right}, {"NOTE"}});
  int created = 0;
  for (const v1::Study& study : studies) {
    const std::string text = study_to_json(study);
    const int runs = static_cast<int>(study_run_count(study));
    if (args.dry_run) {
      if (args.json)
        answer.push_back(json::parse(text));
      else
        table.add_row({"-", study.name(), spans_text(study), std::to_string(study.particles()),
                       std::to_string(runs), "not submitted (--dry-run)"});
      continue;
    }
    v1::SubmitStudyRequest request;
    request.set_study_json(text);
    request.set_request_id(campaign_request_id(text));
    grpc::ClientContext context;
    connection.prepare_unary(context);
    v1::SubmitStudyResponse response;
    check(connection.stub().SubmitStudy(&context, request, &response));
    if (!response.existed()) ++created;
    const v1::StudyRecord& record = response.study();
    if (args.json) {
      answer.push_back({{"id", record.id()},
                        {"name", study.name()},
                        {"existed", response.existed()},
                        {"state", state_name(record.state())},
                        {"runs", runs}});
    } else {
      table.add_row({record.id(), study.name(), spans_text(study),
                     std::to_string(study.particles()), std::to_string(runs),
                     response.existed()
                         ? "submitted before: nothing new (" + state_name(record.state()) + ")"
                         : std::string("submitted")});
    }
  }
  if (args.json) {
    out << answer.dump(2) << '\n';
  } else {
    out << table.render();
    if (!args.dry_run)
      out << created << " of " << studies.size() << " studies new; follow them with granular "
          << "watch STUDY, then granular results STUDY\n";
  }
  out << std::flush;
  return 0;
}

void register_campaign_command(CLI::App& app, Commands& commands) {
  CLI::App* campaign =
      app.add_subcommand("campaign", "Submit a preset campaign of studies (docs/campaign.md)");
  campaign->require_subcommand(1);
  const auto add = [&](CampaignPreset preset, const char* name, const char* help) {
    auto args = std::make_shared<CampaignArgs>();
    args->preset = preset;
    CLI::App* sub = campaign->add_subcommand(name, help);
    sub->add_option_function<std::string>(
           "--scale",
           [args](const std::string& text) {
             try {
               args->options.scale = parse_campaign_scale(text);
             } catch (const std::invalid_argument& e) {
               throw CLI::ValidationError("--scale", e.what());
             }
           },
           "reduced (I 1e-2, 100 % strain, the fewest grains each S allows, at least 300) or "
           "full (10 000 grains, I 1e-3, 400 %); default reduced")
        ->check(CLI::IsMember({"reduced", "full"}));
    sub->add_option("--seeds", args->options.seeds, "Seeds 1..N of every S (default 1)")
        ->check(CLI::Range(1, 1000));
    if (preset == CampaignPreset::Scaling)
      sub->add_option("--cut", args->options.cut,
                      "The largest size the scaled samples keep, as the prototype's normalised "
                      "size u in (0.5, 1) (default 0.75)");
    sub->add_flag("--dry-run", args->dry_run, "Print the studies (with --json: their files)");
    sub->add_flag("--json", args->json, "Print the answer as JSON");
    commands.push_back({sub,
                        [args](Connection& c, std::ostream& out, std::ostream& err) {
                          return submit_campaign(c, *args, out, err);
                        },
                        [args] { return args->dry_run; }});
  };
  add(CampaignPreset::Paper, "paper",
      "The paper's campaign: cases A and B, S 0 to 0.9, lambda 1 to 5 (one study per case and "
      "grain count); a second call creates nothing new");
  add(CampaignPreset::Scaling, "scaling",
      "The scaling-method study: per case, prototypes at S 0.6 (reduced; full: 0.3, 0.6, 0.9) "
      "and their scalped, replaced and parallel-graded samples; a second call creates nothing "
      "new");
}

}  // namespace granular::client
