// A scaling-method study (Study.scaling): its validation (study/study_validation.hpp), its
// expansion into prototypes and their scaled samples with names (study/study_runs.hpp,
// expand_study), its JSON form, and the campaign preset (study/paper_campaign.hpp).
#include <gtest/gtest.h>

#include <functional>
#include <set>
#include <string>
#include <vector>

#include "protocol/scaled_samples.hpp"
#include "study/paper_campaign.hpp"
#include "study/study_json.hpp"
#include "study/study_runs.hpp"
#include "study/study_validation.hpp"

namespace granular {
namespace {

using granular::v1::Study;

Study scaling_study() {
  Study s;
  s.set_case_(Study::A);
  s.add_size_spans(0.5);
  s.add_size_spans(0.7);
  s.add_seeds(3);
  s.add_seeds(4);
  s.set_lambda_min(1.0);
  s.set_lambda_max(3.0);
  s.set_particles(400);
  s.mutable_scaling()->set_cut(0.8);
  return s;
}

// The field of the StudyError that f throws, and its message.
std::pair<std::string, std::string> refusal(const std::function<void()>& f) {
  try {
    f();
  } catch (const StudyError& e) {
    return {e.field, e.what()};
  }
  return {"<none thrown>", ""};
}

TEST(ScalingStudy, EachRunIsFollowedByItsFiveScaledSamplesNamedByMethod) {
  const Study study = scaling_study();
  const std::vector<StudyRun> runs = expand_study(study);
  ASSERT_EQ(runs.size(), 2u * 2u * 6u);
  const std::vector<std::string> methods = {"scalping-kept", "scalping-redrawn", "replacement-kept",
                                            "replacement-redrawn", "parallel"};
  std::set<std::string> names, hashes;
  std::size_t i = 0;
  for (const double span : {0.5, 0.7})
    for (const std::uint64_t seed : {3u, 4u}) {
      const StudyRun& prototype = runs[i];
      EXPECT_EQ(prototype.params.size_span, span);
      EXPECT_EQ(prototype.params.seed, seed);
      EXPECT_EQ(prototype.params.shape_case, ShapeCase::A);
      EXPECT_EQ(prototype.name, run_name(prototype.params));
      // The scaled samples are those of protocol/scaled_samples.hpp, to the bit.
      const std::vector<ScaledSample> expected = scaled_samples(prototype.params, 0.8);
      ASSERT_EQ(expected.size(), 5u);
      for (std::size_t k = 0; k < 5; ++k) {
        const StudyRun& r = runs[i + 1 + k];
        EXPECT_EQ(expected[k].key(), methods[k]);
        EXPECT_EQ(r.name, prototype.name + "-" + methods[k]);
        EXPECT_EQ(canonical_run_text(r.params), canonical_run_text(expected[k].params)) << r.name;
        EXPECT_EQ(r.params.seed, seed);
      }
      i += 6;
    }
  for (const StudyRun& r : runs) {
    EXPECT_TRUE(names.insert(r.name).second) << r.name;
    EXPECT_TRUE(hashes.insert(canonical_run_hash(r.params)).second) << r.name;
  }
  // expand_runs is the same runs without the names, and the defaults change nothing.
  const std::vector<RunParams> plain = expand_runs(study);
  ASSERT_EQ(plain.size(), runs.size());
  for (std::size_t k = 0; k < plain.size(); ++k)
    EXPECT_EQ(canonical_run_text(plain[k]), canonical_run_text(runs[k].params));
  const std::vector<StudyRun> again = expand_study(with_defaults(study));
  for (std::size_t k = 0; k < runs.size(); ++k)
    EXPECT_EQ(again[k].name, runs[k].name);
}

TEST(ScalingStudy, TheCutDefaultsAndTheStudyReadsBackFromJson) {
  Study s = scaling_study();
  s.mutable_scaling()->clear_cut();
  EXPECT_EQ(with_defaults(s).scaling().cut(), kDefaultScalingCut);
  const std::vector<StudyRun> runs = expand_study(s);
  EXPECT_EQ(canonical_run_text(runs[1].params),
            canonical_run_text(scaled_samples(runs[0].params, kDefaultScalingCut)[0].params));
  // Without "scaling" a study is no scaling study, and its runs keep their names and hashes.
  Study plain = scaling_study();
  plain.clear_scaling();
  ASSERT_EQ(expand_study(plain).size(), 4u);
  EXPECT_EQ(canonical_run_hash(expand_study(plain)[1].params), canonical_run_hash(runs[6].params));
  EXPECT_EQ(expand_study(plain)[1].name, runs[6].name);

  const Study read = parse_study_json(
      R"({"case": "B", "sizeSpans": [0.6], "particles": 300, "scaling": {"cut": 0.7}})");
  ASSERT_TRUE(read.has_scaling());
  EXPECT_EQ(read.scaling().cut(), 0.7);
  EXPECT_EQ(expand_study(read).size(), 6u);
  EXPECT_EQ(expand_study(read)[5].name, "B-S0.600-seed1-parallel");
  const Study round = parse_study_json(study_to_json(read));
  EXPECT_EQ(round.scaling().cut(), 0.7);
  // An empty object is a scaling study at the default cut.
  EXPECT_EQ(
      expand_study(
          parse_study_json(R"({"case": "B", "sizeSpans": [0.6], "particles": 300, "scaling": {}})"))
          .size(),
      6u);
}

TEST(ScalingStudy, WhatCannotBeScaledIsRefusedByField) {
  struct Bad {
    std::function<void(Study&)> change;
    std::string field, value;  // the field named, and the bad value in the message
  };
  const std::vector<Bad> bad = {
      {[](Study& s) { s.mutable_scaling()->set_cut(0.5); }, "scaling.cut", "0.5"},
      {[](Study& s) { s.mutable_scaling()->set_cut(1.0); }, "scaling.cut", "1"},
      {[](Study& s) { s.mutable_scaling()->set_cut(std::nan("")); }, "scaling.cut", "nan"},
      {[](Study& s) {
         s.set_case_(Study::CUSTOM);
         auto* p = s.add_custom_lambda();
         p->set_u(0.0);
         p->set_lambda(2.0);
       },
       "case", "CUSTOM"},
      {[](Study& s) {
         for (const auto& [u, passing] : {std::pair{0.0, 0.0}, {0.5, 0.8}, {1.0, 1.0}}) {
           auto* p = s.add_psd();
           p->set_u(u);
           p->set_passing(passing);
         }
       },
       "psd", "3 points"},
      {[](Study& s) { s.set_size_spans(1, 0.0); }, "size_spans[1]", "0"},
      {[](Study& s) {
         s.clear_seeds();
         for (int k = 1; k <= 8334; ++k)
           s.add_seeds(static_cast<std::uint64_t>(k));
       },
       "seeds", "100008 runs"},
      // Runs named alike: S to 3 decimals.
      {[](Study& s) { s.add_size_spans(0.5004); }, "size_spans[2]", "0.5004"},
      {[](Study& s) {
         for (int k = 0; k < 100; ++k)
           s.add_size_spans(0.1 + 0.001 * k);
       },
       "size_spans", "102"},
      // The parallel-graded sample of 150 000 grains at S = 0.7 needs more than the limit.
      {[](Study& s) { s.set_particles(150000); }, "particles", "150000"},
  };
  for (const Bad& b : bad) {
    Study s = scaling_study();
    b.change(s);
    const auto [field, message] = refusal([&] { validate_study(s); });
    EXPECT_EQ(field, b.field) << message;
    EXPECT_NE(message.find(b.value), std::string::npos) << message;
    EXPECT_EQ(refusal([&] { expand_study(s); }).first, b.field);
  }
  // The uniform grading's own table is no grading.
  Study diagonal = scaling_study();
  for (const double x : {0.0, 1.0}) {
    auto* p = diagonal.add_psd();
    p->set_u(x);
    p->set_passing(x);
  }
  EXPECT_NO_THROW(validate_study(diagonal));
  // Too many runs with no seeds given is the spans' doing.
  Study many = scaling_study();
  many.clear_seeds();
  many.clear_size_spans();
  for (int k = 0; k < 100; ++k)
    many.add_size_spans(0.05 + 0.002 * k);
  EXPECT_NO_THROW(validate_study(many));
  // The same study without scaling is valid: the refusals are the scaling's.
  Study s = scaling_study();
  s.set_size_spans(1, 0.0);
  s.clear_scaling();
  EXPECT_NO_THROW(validate_study(s));
}

TEST(ScalingCampaign, EachCaseOneScalingStudyOfTheCampaignsSamples) {
  for (const CampaignScale scale : {CampaignScale::Reduced, CampaignScale::Full}) {
    SCOPED_TRACE(to_string(scale));
    CampaignOptions options{scale, 3, 0.7};
    const std::vector<Study> studies = scaling_campaign(options);
    ASSERT_EQ(studies.size(), 2u);
    EXPECT_EQ(studies[0].case_(), Study::A);
    EXPECT_EQ(studies[1].case_(), Study::B);
    // Its prototypes are the paper campaign's runs at those spans, to the hash.
    std::set<std::string> paper;
    for (const Study& s : paper_campaign(options))
      for (const RunParams& r : expand_runs(s))
        paper.insert(canonical_run_hash(r));
    for (const Study& s : studies) {
      EXPECT_NO_THROW(validate_study(s));
      ASSERT_TRUE(s.has_scaling());
      EXPECT_EQ(s.scaling().cut(), 0.7);
      EXPECT_EQ(s.seeds_size(), 3);
      EXPECT_NE(s.name().find("cut 0.7"), std::string::npos) << s.name();
      const std::vector<double> spans(s.size_spans().begin(), s.size_spans().end());
      if (scale == CampaignScale::Reduced)
        EXPECT_EQ(spans, std::vector<double>{kReducedScalingSpan});
      else
        EXPECT_EQ(spans, (std::vector<double>{0.3, 0.6, 0.9}));
      const std::vector<StudyRun> runs = expand_study(s);
      EXPECT_EQ(runs.size(), spans.size() * 3 * 6);
      for (std::size_t k = 0; k < runs.size(); ++k)  // each prototype, then its five copies
        EXPECT_EQ(paper.count(canonical_run_hash(runs[k].params)), k % 6 == 0 ? 1u : 0u)
            << runs[k].name;
    }
  }
  CampaignOptions bad{CampaignScale::Reduced, 1, 0.4};
  EXPECT_EQ(refusal([&] { scaling_campaign(bad); }).first, "scaling.cut");
  bad = {CampaignScale::Reduced, 0, 0.75};
  EXPECT_THROW(scaling_campaign(bad), std::invalid_argument);
}

}  // namespace
}  // namespace granular
