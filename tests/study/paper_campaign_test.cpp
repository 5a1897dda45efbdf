// The paper's campaign as studies (study/paper_campaign.hpp): every size span of both cases
// once, valid studies, the scale's values, grains enough for each span and no more than the
// scale asks, and case B at S = 0 the same run as case A's.
#include "study/paper_campaign.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "protocol/sample.hpp"
#include "study/study_json.hpp"
#include "study/study_runs.hpp"
#include "study/study_validation.hpp"

namespace granular {
namespace {

using granular::v1::Study;

// The grains validation asks at least for, at one case and span (lambda 1 to 5).
int needed(Study::ShapeCase c, double s) {
  RunParams p;
  p.shape_case = c == Study::A ? ShapeCase::A : ShapeCase::B;
  p.size_span = s;
  p.lambda_min = 1.0;
  p.lambda_max = 5.0;
  return sample_scale(p).min_particles;
}

TEST(PaperCampaign, EverySpanOfBothCasesOnceInValidStudies) {
  for (const CampaignScale scale : {CampaignScale::Reduced, CampaignScale::Full}) {
    SCOPED_TRACE(to_string(scale));
    const std::vector<Study> studies = paper_campaign({scale, 3});
    std::map<Study::ShapeCase, std::vector<double>> spans;
    std::set<std::string> names;
    for (const Study& s : studies) {
      EXPECT_NO_THROW(validate_study(s)) << s.name();
      EXPECT_TRUE(names.insert(s.name()).second) << "two studies named " << s.name();
      for (const double x : s.size_spans())
        spans[s.case_()].push_back(x);
      // Every field is written out, so a default changed later does not change the campaign.
      EXPECT_TRUE(s.has_particles() && s.has_lambda_min() && s.has_lambda_max() &&
                  s.has_friction() && s.has_wall_friction() && s.has_inertial_number() &&
                  s.has_pressure() && s.has_target_strain())
          << s.name();
      EXPECT_TRUE(s.solver().has_time_step() && s.solver().has_tolerance() &&
                  s.solver().has_max_iterations() && s.solver().has_theta() &&
                  s.solver().has_method())
          << s.name();
      EXPECT_EQ(s.lambda_min(), 1.0);
      EXPECT_EQ(s.lambda_max(), 5.0);
      EXPECT_EQ(s.friction(), 0.4);
      EXPECT_EQ(s.wall_friction(), 0.4);
      EXPECT_EQ(s.pressure(), 1.0);
      EXPECT_EQ(s.solver().method(), "anderson");
      EXPECT_EQ(std::vector<std::uint64_t>(s.seeds().begin(), s.seeds().end()),
                (std::vector<std::uint64_t>{1, 2, 3}));
      // The study text reads back as the same study.
      EXPECT_EQ(study_to_json(parse_study_json(study_to_json(s))), study_to_json(s));
    }
    ASSERT_EQ(spans.size(), 2u);
    for (auto& [c, got] : spans) {
      std::sort(got.begin(), got.end());
      ASSERT_EQ(got.size(), 10u) << "case " << c;
      for (int i = 0; i < 10; ++i)
        EXPECT_DOUBLE_EQ(got[i], i / 10.0) << "case " << c;
    }
  }
}

TEST(PaperCampaign, TheScalesTakeTheirGrainsStrainsAndInertialNumbers) {
  for (const Study& s : paper_campaign({CampaignScale::Full, 1})) {
    EXPECT_EQ(s.particles(), 10000) << s.name();
    EXPECT_EQ(s.inertial_number(), 1e-3) << s.name();
    EXPECT_EQ(s.target_strain(), 4.0) << s.name();
    EXPECT_EQ(s.size_spans_size(), 10) << s.name();  // one study per case
  }
  std::map<std::pair<int, double>, int> grains;  // (case, S) -> particles
  for (const Study& s : paper_campaign({CampaignScale::Reduced, 1})) {
    EXPECT_EQ(s.inertial_number(), 1e-2) << s.name();
    EXPECT_EQ(s.target_strain(), 1.0) << s.name();
    for (const double x : s.size_spans()) {
      // The fewest grains the span allows, but at least the floor: no span gets more than it
      // needs for its own sake, even in a study shared with spans that need fewer.
      EXPECT_EQ(s.particles(), std::max(kReducedMinParticles, needed(s.case_(), x)))
          << s.name() << ", S " << x;
      grains[{s.case_(), x}] = s.particles();
    }
  }
  // Case A needs more grains as its longest grains grow with S (2 220 at S = 0.9), case B
  // never more than the floor.
  EXPECT_EQ(grains.at({Study::A, 0.9}), 2220);
  EXPECT_EQ(grains.at({Study::A, 0.0}), kReducedMinParticles);
  for (int i = 0; i < 10; ++i)
    EXPECT_EQ(grains.at({Study::B, i / 10.0}), kReducedMinParticles);
  // Consecutive spans needing the same count share a study, so the reduced campaign is few
  // studies, not one per span.
  EXPECT_LT(paper_campaign({CampaignScale::Reduced, 1}).size(), 10u);
}

TEST(PaperCampaign, CaseBAtZeroSpanIsCaseAsRun) {
  for (const CampaignScale scale : {CampaignScale::Reduced, CampaignScale::Full}) {
    std::map<std::string, int> hashes;  // canonical hash -> runs with it
    int runs = 0;
    for (const Study& s : paper_campaign({scale, 2}))
      for (const RunParams& r : expand_runs(s)) {
        ++hashes[canonical_run_hash(r)];
        ++runs;
      }
    EXPECT_EQ(runs, 2 * 10 * 2);
    // Two seeds at S = 0 are shared by the cases; every other run is its own.
    EXPECT_EQ(hashes.size(), std::size_t(runs - 2)) << to_string(scale);
  }
}

TEST(PaperCampaign, BadOptionsAreRefusedByName) {
  EXPECT_EQ(parse_campaign_scale("reduced"), CampaignScale::Reduced);
  EXPECT_EQ(parse_campaign_scale("full"), CampaignScale::Full);
  try {
    parse_campaign_scale("huge");
    ADD_FAILURE() << "scale huge accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("huge"), std::string::npos) << e.what();
  }
  for (const int seeds : {0, -1, 1001}) {
    try {
      paper_campaign({CampaignScale::Reduced, seeds});
      ADD_FAILURE() << "seeds " << seeds << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(std::to_string(seeds)), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace granular
