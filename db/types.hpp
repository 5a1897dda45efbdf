// The plain values the store takes and returns. Times are unix milliseconds, always passed in
// by the caller (`now_ms`), so that tests control the clock.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace granular::db {

// The state of a run, and the state derived for a study from its runs (docs/store.md).
enum class RunState : unsigned char { Queued, Running, Succeeded, Failed, Cancelled };
using StudyState = RunState;

// "QUEUED", "RUNNING", "SUCCEEDED", "FAILED", "CANCELLED": the stored spelling.
const char* to_string(RunState state);
// The inverse of to_string; throws std::invalid_argument naming `text` otherwise.
RunState parse_run_state(std::string_view text);

struct RunCounts {
  std::int64_t queued = 0, running = 0, succeeded = 0, failed = 0, cancelled = 0;
  std::int64_t total() const { return queued + running + succeeded + failed + cancelled; }
  friend bool operator==(const RunCounts&, const RunCounts&) = default;
};

// What the store holds, at one moment, for the server's metrics (server/metrics.hpp).
struct StoreGauges {
  std::int64_t studies_queued = 0, studies_running = 0, studies_succeeded = 0, studies_failed = 0,
               studies_cancelled = 0;
  RunCounts runs;
  std::int64_t claimable = 0;        // queued runs a worker may claim now (the queue's depth)
  std::int64_t leases_expiring = 0;  // running runs whose lease ends within the window
  std::int64_t workers_seen = 0;     // workers heard from within the window
  std::int64_t workers_known = 0;
  std::int64_t artifacts = 0, artifact_bytes = 0;
};

// ---- submitting ----------------------------------------------------------------------------

struct NewRun {
  double size_span = 0.0;
  std::uint64_t seed = 1;
  std::string name;         // e.g. "A-S0.500-seed1"
  std::string params_hash;  // canonical_run_hash: 64 lowercase hex digits
  std::string params_text;  // canonical_run_text
};

struct NewStudy {
  std::string request_id;  // empty: no idempotency key
  std::string name;
  std::string study_json;  // the study as protobuf JSON (with defaults filled in)
  std::vector<NewRun> runs;
  int max_attempts = 3;  // per run, >= 1
};

struct SubmitOutcome {
  std::string study_id;
  std::vector<std::string> run_ids;  // in the order of NewStudy::runs
  bool existed = false;              // the request id was known: nothing was created
  int reused = 0;   // runs created SUCCEEDED from an earlier identical run's result
  int waiting = 0;  // runs created QUEUED waiting on an identical run in flight
};

// ---- reading -------------------------------------------------------------------------------

struct StudySummary {
  std::string id;
  std::string request_id;  // empty when none was given
  std::string name;
  std::int64_t created_at = 0;
  bool cancel_requested = false;
  RunCounts runs;
  StudyState state = StudyState::Queued;
};

struct StudyRecord {
  StudySummary summary;
  std::string study_json;
};

struct RunRecord {
  std::string id;
  std::string study_id;
  int ordinal = 0;
  double size_span = 0.0;
  std::uint64_t seed = 0;
  std::string name;
  std::string params_hash;
  std::string params_text;
  RunState state = RunState::Queued;
  int attempts = 0;
  int max_attempts = 0;
  std::optional<std::string> lease_owner;
  std::optional<std::int64_t> lease_expires_at;
  std::optional<std::int64_t> last_heartbeat_at;
  double progress_strain = 0.0;
  std::optional<std::string> last_error;
  // SUCCEEDED: the run whose result was copied; QUEUED: the in-flight run this one waits for.
  std::optional<std::string> reused_from;
  std::int64_t created_at = 0;
  std::optional<std::int64_t> started_at;  // the first claim
  std::optional<std::int64_t> finished_at;
};

// A page request. filter grammar (docs/store.md):
//   filter := "" | term { "AND" term }      term := key "=" value
//   value  := bare word (no blank, no '"') | '"' text '"' with \" and \\ escapes
// keys: state (QUEUED, RUNNING, SUCCEEDED, FAILED, CANCELLED) and name (exact match).
struct ListQuery {
  int page_size = 0;       // 0: 50; above 1000: 1000; negative: refused
  std::string page_token;  // empty: the first page; else next_page_token of the previous page
  std::string filter;
};

template <class T>
struct Page {
  std::vector<T> items;
  std::string next_page_token;  // empty on the last page
};

// ---- worker side ---------------------------------------------------------------------------

struct Artifact {
  std::string run_id;
  std::string kind;  // "archive", "checkpoint", ...
  std::string path;
  std::int64_t size = 0;
  std::string sha256;
  std::int64_t created_at = 0;
};

struct Lease {
  std::string run_id;
  std::string study_id;
  std::string study_json;
  std::string name;
  std::string params_hash;
  std::string params_text;
  double size_span = 0.0;
  std::uint64_t seed = 0;
  int attempt = 0;  // 1 for the first claim
  int max_attempts = 0;
  std::int64_t lease_expires_at = 0;
  std::optional<Artifact> checkpoint;  // set when an earlier attempt left one: resume from it
  bool has_checkpoint() const { return checkpoint.has_value(); }
};

struct HeartbeatReply {
  bool lease_ok = false;              // false: stop the run, report nothing more
  bool cancel = false;                // the study is cancelled; the run is CANCELLED already
  std::int64_t lease_expires_at = 0;  // the new expiry when lease_ok
};

// One time-series row; the fields of SeriesRow (protocol/simple_shear.hpp).
struct MetricRow {
  std::int64_t step = 0;
  double strain = 0.0, time = 0.0;
  double solid_fraction = 0.0;
  double sxx = 0.0, syy = 0.0, sxy = 0.0;
  double p = 0.0, q = 0.0, q_over_p = 0.0;
  double coordination = 0.0, floating_fraction = 0.0;
  double wall_normal = 0.0, wall_shear = 0.0;
  int nlgs_iterations = 0;
  double nlgs_residual = 0.0;
  double max_penetration = 0.0;
  double kinetic_energy = 0.0;
  double balance_yy = 0.0, balance_xy = 0.0;
  double unbalanced_mean = 0.0, unbalanced_max = 0.0;
  double capped_fraction = 0.0;
};

struct MeanStd {
  double mean = 0.0, std = 0.0;
};

// The steady state of a finished run (the last 20 % of strain).
struct RunResult {
  MeanStd solid_fraction, q_over_p, p, coordination, floating_fraction;
  double from_strain = 0.0;
  int rows = 0;
  std::string result_json;  // everything, compression summary included
};

// One line of a study's results table.
struct StudyResultRow {
  std::string run_id;
  std::string name;
  std::string shape_case;  // "A", "B" or "CUSTOM", from the run's canonical text
  double size_span = 0.0;
  std::uint64_t seed = 0;
  RunState state = RunState::Queued;
  std::optional<std::string> reused_from;
  std::optional<RunResult> result;  // absent until the run succeeded
};

struct WorkerRecord {
  std::string id;
  std::string host;
  int slots = 0;
  std::int64_t registered_at = 0;
  std::int64_t last_seen = 0;
};

}  // namespace granular::db
