// The JSON form of a study (the on-disk study file, and what the CLI sends): protobuf's JSON
// mapping of granular.v1.Study (proto/granular/v1/study.proto).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "granular/v1/study.pb.h"
#include "study/study_error.hpp"
#include "study/study_validation.hpp"

namespace granular {

// Bounds on a study's JSON text, checked before any parsing (so that memory stays proportional
// to the text): its size, how deeply lists and objects nest (a study needs 3 levels), and the
// entries of one list (as many as a study may have runs).
inline constexpr std::size_t kMaxStudyJsonBytes = 4u << 20;  // gRPC's default message limit
inline constexpr std::size_t kMaxStudyJsonDepth = 32;
inline constexpr std::size_t kMaxStudyJsonListEntries = kMaxRunsPerStudy;

// Where `text` stops being UTF-8 (RFC 3629: no overlong forms, no surrogates, nothing above
// U+10FFFF): the offset of the first byte that is not part of a valid character, or npos.
std::size_t first_invalid_utf8(std::string_view text);

// Parses a study. Field names may be lowerCamelCase ("sizeSpans", protobuf's JSON names) or the
// .proto names ("size_spans"); enum values are the names "A", "B", "CUSTOM" (or their numbers);
// 64-bit seeds may be numbers or strings; "NaN", "Infinity" are parsed as protobuf JSON allows
// (and refused later by validate_study).
//
// Throws StudyError, with the field's path where one is known, on:
//  - text beyond one of the bounds above, naming the bound, or not UTF-8, naming the byte:
//    field "";
//  - text that is not strict JSON (RFC 8259), or whose root is not an object: field "";
//  - an unknown field ("solver.bogus"), or a value of the wrong type or out of the field's
//    type range ("size_spans[1]", "particles"): the message is protobuf's parse message;
//  - a field given twice, also as its two spellings ("sizeSpans" and "size_spans"), a null
//    inside a list, a list inside a list, or a single value where a list is expected: protobuf
//    would silently take the last value, drop the null, flatten the lists, or wrap the value
//    in a list.
// A null field value means "not given" (protobuf JSON). Does NOT check ranges: call
// validate_study (expand_runs does).
granular::v1::Study parse_study_json(std::string_view json);

// The study as protobuf JSON: lowerCamelCase names, only the fields that are set (defaults are
// not filled in: see with_defaults in study/study_runs.hpp), 64-bit seeds as strings, indented.
// parse_study_json(study_to_json(s)) gives back s.
std::string study_to_json(const granular::v1::Study& study);

}  // namespace granular
