// A study expands into runs: one RunParams per (size span S, seed), the unit of work of the
// queue (docs/service.md). Identical runs, from whatever study, share one canonical hash,
// so that they are computed once.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "granular/v1/study.pb.h"
#include "protocol/run_params.hpp"
#include "study/study_error.hpp"

namespace granular {

// The study with every default filled in (protocol/run_params.hpp): each unset optional scalar
// set to its default, and seeds [1] when empty. Does not validate. Handy to store or show the
// study that will actually run; expand_runs(with_defaults(s)) == expand_runs(s).
granular::v1::Study with_defaults(const granular::v1::Study& study);

// Validates the study (validate_study, throws StudyError), then returns its runs in this
// order: size_spans outer, seeds inner (S0 seed0, S0 seed1, ..., S1 seed0, ...), defaults
// applied, seeds [1] when none are given; in a scaling study each followed by its scaled
// samples (expand_study). name and description are not part of a run. At
// S = 0 a case-B run is case A's (the same sample: protocol/sample.hpp), so it shares its hash.
std::vector<RunParams> expand_runs(const granular::v1::Study& study);

// The protocol's shape case of a study's case. Throws StudyError (field "case") for a value
// that is not A, B or CUSTOM.
ShapeCase shape_case_of(granular::v1::Study::ShapeCase c);

// A run of a study with the name the server stores for it.
struct StudyRun {
  RunParams params;
  // run_name(params); a scaled sample's: its prototype's + "-" + ScaledSample::key()
  std::string name;
};

// expand_runs with names. A scaling study (Study.scaling) has after each (S, seed) run, the
// prototype, its five scaled samples (protocol/scaled_samples.hpp) in scaled_samples' order,
// named by the prototype's name and their method: "A-S0.500-seed1-scalping-kept", ...,
// "A-S0.500-seed1-parallel". Names are unique where the study's size spans differ in their
// third decimal. expand_runs(s)[i] == expand_study(s)[i].params.
std::vector<StudyRun> expand_study(const granular::v1::Study& study);

// How many runs a valid study expands into, without expanding it: size_spans x seeds (seeds
// [1] when none), times 6 in a scaling study.
std::size_t study_run_count(const granular::v1::Study& study);

// The canonical text of a run, the input of canonical_run_hash. ASCII, one "key=value\n" line
// per RunParams field, in declaration order, after a format line:
//
//   granular-run/1
//   shape_case=A                     A | B | CUSTOM
//   size_span=0.5
//   lambda_min=1
//   lambda_max=5
//   custom_lambda=0:1,0.5:2.5,1:5    u:lambda pairs in table order; empty when no table
//   particles=1000
//   seed=1
//   friction=0.4
//   wall_friction=0.4
//   inertial_number=0.001
//   pressure=1
//   target_strain=4
//   time_step=0.002
//   tolerance=0.0001666
//   max_iterations=10000
//   theta=0.5
//   output_every_strain=0.01
//   checkpoint_every_strain=0.1
//
// Integers in decimal. Doubles as the shortest decimal that reads back as the same double
// (std::to_chars), so every bit counts and the text is the same on every host and locale;
// -0 is written as 0, nan as "nan", infinities as "inf" / "-inf". Adding, removing or
// reinterpreting a field of RunParams must change the format line (granular-run/2), which
// changes every hash; study_runs.cpp refuses to compile when RunParams gains or loses a field.
std::string canonical_run_text(const RunParams& run);

// The RunParams a canonical text describes: the inverse of canonical_run_text, so that
// canonical_run_text(parse_canonical_run_text(t)) == t, exactly. Throws std::invalid_argument
// naming the bad line for any other text (another format line, a field missing or out of
// order, a value the writer would have written differently).
RunParams parse_canonical_run_text(std::string_view text);

// The run a lease names: parse_canonical_run_text(text) after checking that the text's SHA-256
// is params_hash (std::invalid_argument naming both otherwise). One hash, no study expansion.
RunParams canonical_run_params(std::string_view text, std::string_view params_hash);

// SHA-256 of canonical_run_text(run), 64 lowercase hex digits.
std::string canonical_run_hash(const RunParams& run);

// "A-S0.500-seed1": case, size span (3 decimals) and seed; the name of a run in tables and of
// its files. Not unique in general (two size spans closer than 5e-4), the run id is.
std::string run_name(const RunParams& run);

}  // namespace granular
