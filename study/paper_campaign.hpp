// The paper's campaign as studies (docs/campaign.md): both size-shape correlations (case A,
// large grains elongated; case B, large grains round) over the size spans S = 0, 0.1, ..., 0.9,
// elongations lambda 1 to 5, friction 0.4 between grains and with the glued walls, simple shear
// at the inertial number under the pressure 1.
//
// Two scales:
//   full     the paper's: 10 000 grains at every S, I = 1e-3, gamma = 4 (400 %); one study
//            per case;
//   reduced  the same campaign, small enough for a 2-core machine: I = 1e-2, gamma = 1 (100 %),
//            and at each S the fewest grains that validation accepts for it
//            (sample_scale's min_particles, protocol/sample.hpp), but at least
//            kReducedMinParticles. Case A's longest grains grow with S, so it needs 300 grains
//            up to S = 0.5 and 2 220 at S = 0.9; the spans that need the same count share one
//            study.
// A study holds one particle count for all of its spans, so a scale gives one study per case
// and per count, in order of case then S. Case B at S = 0 is case A's run (study_runs.hpp),
// so the service computes it once for both.
//
// The scaling-method study of the same samples (docs/campaign.md, "Scaling methods"): per case
// one scaling study (Study.scaling) whose prototypes are the campaign's runs at the spans
// kFullScalingSpans (full) or kReducedScalingSpan (reduced, S = 0.6: the widest span whose
// case-A prototype and scaled samples stay near 300 to 500 grains), with their five scaled
// samples each.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "granular/v1/study.pb.h"
#include "protocol/scaled_samples.hpp"

namespace granular {

enum class CampaignScale : unsigned char { Reduced, Full };

// "reduced" or "full", and back; parse throws std::invalid_argument naming the text.
const char* to_string(CampaignScale scale);
CampaignScale parse_campaign_scale(std::string_view text);

inline constexpr int kReducedMinParticles = 300;
inline constexpr int kFullParticles = 10000;

inline constexpr double kReducedScalingSpan = 0.6;
inline constexpr double kFullScalingSpans[] = {0.3, 0.6, 0.9};

struct CampaignOptions {
  CampaignScale scale = CampaignScale::Reduced;
  int seeds = 1;                    // seeds 1..seeds of every S; in [1, 1000]
  double cut = kDefaultScalingCut;  // scaling study only: ScalingSettings.cut, in (0.5, 1)
};

// The studies of the paper's campaign, every field set from this file's constants (nothing is
// left to the defaults of RunParams, so a later change of a default does not change the
// campaign's texts). Each one passes validate_study.
// Throws std::invalid_argument for seeds out of range.
std::vector<granular::v1::Study> paper_campaign(const CampaignOptions& options);

// The scaling-method studies: case A, then case B, each a scaling study of the spans above
// with the campaign's grains for the widest of them, seeds 1..seeds and options.cut. Throws
// std::invalid_argument for seeds out of range, and validation's StudyError for a cut out of
// range (naming scaling.cut).
std::vector<granular::v1::Study> scaling_campaign(const CampaignOptions& options);

}  // namespace granular
