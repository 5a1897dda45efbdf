// libFuzzer target: a study's JSON text through the reader and the validation, as the server
// takes it from any client (study/study_json.hpp, study/study_runs.hpp). Anything may be
// refused with a StudyError; nothing may crash, hang or use memory beyond the text's size.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "study/study_json.hpp"
#include "study/study_runs.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const granular::v1::Study study = granular::parse_study_json(text);
    // Up to the bound on runs: expanding 100 000 runs is the server's work too.
    (void)granular::expand_runs(study);
    (void)granular::study_to_json(study);
  } catch (const granular::StudyError&) {
  }
  return 0;
}
