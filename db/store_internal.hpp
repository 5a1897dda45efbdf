// Shared by the store's source files only: row readers, argument checks, filters, page tokens.
#pragma once

#include <cstdint>
#include <cstring>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "db/database.hpp"
#include "db/types.hpp"

namespace granular::db::detail {

// SQLite integers are signed 64-bit; a seed keeps its bits.
inline std::int64_t seed_to_sql(std::uint64_t seed) {
  std::int64_t v;
  std::memcpy(&v, &seed, sizeof v);
  return v;
}
inline std::uint64_t seed_from_sql(std::int64_t v) {
  std::uint64_t seed;
  std::memcpy(&seed, &v, sizeof seed);
  return seed;
}

// Throws std::invalid_argument "<what> must not be empty" when `value` is.
void require_nonempty(std::string_view what, std::string_view value);
// Throws std::invalid_argument naming `what` unless value > 0.
void require_positive(std::string_view what, std::int64_t value);

// The columns read_run expects, in its order, for a query "SELECT <kRunColumns> FROM runs r".
inline constexpr std::string_view kRunColumns =
    "r.id, r.study_id, r.ordinal, r.size_span, r.seed, r.name, r.params_hash, r.params_text, "
    "r.state, r.attempts, r.max_attempts, r.lease_owner, r.lease_expires_at, "
    "r.last_heartbeat_at, r.progress_strain, r.last_error, r.reused_from, r.created_at, "
    "r.started_at, r.finished_at";
RunRecord read_run(const Statement& s);

// The columns read_study_summary expects, for "SELECT <kStudyColumns> FROM studies s".
inline constexpr std::string_view kStudyColumns =
    "s.id, s.request_id, s.name, s.created_at, s.cancel_requested, s.n_queued, s.n_running, "
    "s.n_succeeded, s.n_failed, s.n_cancelled, s.state";
StudySummary read_study_summary(const Statement& s);

// The results columns read_result expects, from `first` on, for "... FROM results res".
inline constexpr std::string_view kResultColumns =
    "res.solid_fraction_mean, res.solid_fraction_std, res.q_over_p_mean, res.q_over_p_std, "
    "res.p_mean, res.p_std, res.coordination_mean, res.coordination_std, "
    "res.floating_fraction_mean, res.floating_fraction_std, res.from_strain, res.steady_rows, "
    "res.result_json";
RunResult read_result(const Statement& s, int first);

// A parsed filter (the grammar of ListQuery). Only the keys in `allowed` are accepted.
struct Filter {
  std::optional<RunState> state;
  std::optional<std::string> name;
};
Filter parse_filter(std::string_view filter, std::span<const std::string_view> allowed);

// 0 -> 50, above 1000 -> 1000, negative -> std::invalid_argument.
int page_size(const ListQuery& query);

// Page tokens: opaque to clients, they carry the listing they belong to (kind, scope such as
// the study id, and a hash of the filter) and the last key of the page. A token of another
// listing or filter, or one that does not decode, is refused (std::invalid_argument).
struct PageKey {
  std::int64_t number = 0;  // created_at of studies, ordinal of runs
  std::string id;           // id of the last study ("" for runs)
};
std::string encode_page_token(std::string_view kind, std::string_view scope,
                              std::string_view filter, const PageKey& key);
PageKey decode_page_token(std::string_view token, std::string_view kind, std::string_view scope,
                          std::string_view filter);

// Throws LeaseLost (or NotFound) unless `worker_id` holds a live lease on the RUNNING run.
void require_lease(Database& db, const std::string& run_id, const std::string& worker_id,
                   std::int64_t now_ms);

// "A", "B" or "CUSTOM" from a canonical run text's "shape_case=" line ("" when absent).
std::string shape_case_of(std::string_view params_text);

}  // namespace granular::db::detail
