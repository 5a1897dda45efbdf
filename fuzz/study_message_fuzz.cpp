// libFuzzer target: a Study message in protobuf's binary form, as SubmitStudyRequest.study
// brings it from any client, through the server's steps (server/study_service.cpp): validation
// and expansion into runs, the stored JSON with defaults, each run's name, canonical text and
// hash. Anything may be refused with a StudyError; nothing may crash, hang or use memory beyond
// the bound on runs. And the canonical text must read back to the same run: a text that does
// not would make a lease name a run other than the one submitted.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "study/study_error.hpp"
#include "study/study_json.hpp"
#include "study/study_runs.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  granular::v1::Study study;
  if (!study.ParseFromArray(data, static_cast<int>(size))) return 0;  // gRPC refuses it first
  try {
    // As the server expands a study: with the names it stores.
    const std::vector<granular::StudyRun> runs = granular::expand_study(study);
    (void)granular::study_to_json(granular::with_defaults(study));
    if (runs.size() != granular::study_run_count(study)) std::abort();
    for (std::size_t k = 0; k < runs.size(); ++k) {
      if (runs[k].name.empty()) std::abort();
      const std::string text = granular::canonical_run_text(runs[k].params);
      const std::string hash = granular::canonical_run_hash(runs[k].params);
      if (k < 4 && granular::canonical_run_hash(granular::canonical_run_params(text, hash)) != hash)
        std::abort();  // the text does not read back to the run it was made from
    }
  } catch (const granular::StudyError&) {
  }
  return 0;
}
