// The one error type of study parsing and validation (study/study_json.hpp,
// study/study_validation.hpp). The server maps it to INVALID_ARGUMENT, with `field` as the
// offending field (google.rpc.BadRequest.FieldViolation.field uses the same path syntax).
#pragma once

#include <stdexcept>
#include <string>
#include <utility>

namespace granular {

class StudyError : public std::invalid_argument {
 public:
  StudyError(std::string field_path, const std::string& message)
      : std::invalid_argument(message), field(std::move(field_path)) {}

  // Path of the bad field in the study, with the .proto field names whatever spelling the JSON
  // used: "case", "size_spans[1]", "solver.time_step", "custom_lambda[2].u". Unknown fields
  // appear as written ("solver.bogus"). Empty when the text is not JSON at all, or when
  // protobuf's message names no field.
  std::string field;
};

}  // namespace granular
