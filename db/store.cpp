// The Store's construction, the shared row readers and argument checks, and workers.
#include "db/store.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <stdexcept>

#include "db/errors.hpp"
#include "db/migrations.hpp"
#include "db/store_internal.hpp"

namespace granular::db {

namespace {

constexpr std::array<const char*, 5> kStateNames = {"QUEUED", "RUNNING", "SUCCEEDED", "FAILED",
                                                    "CANCELLED"};

std::uint64_t seed_rng() {
  std::random_device device;
  return (static_cast<std::uint64_t>(device()) << 32) ^ device();
}

}  // namespace

const char* to_string(RunState state) {
  return kStateNames.at(static_cast<std::size_t>(state));
}

RunState parse_run_state(std::string_view text) {
  for (std::size_t i = 0; i < kStateNames.size(); ++i) {
    if (text == kStateNames[i]) return static_cast<RunState>(i);
  }
  throw std::invalid_argument("unknown state \"" + std::string(text) +
                              "\" (QUEUED, RUNNING, SUCCEEDED, FAILED or CANCELLED)");
}

namespace detail {

void require_nonempty(std::string_view what, std::string_view value) {
  if (value.empty()) throw std::invalid_argument(std::string(what) + " must not be empty");
}

void require_positive(std::string_view what, std::int64_t value) {
  if (value <= 0) {
    throw std::invalid_argument(std::string(what) + " must be > 0, got " + std::to_string(value));
  }
}

RunRecord read_run(const Statement& s) {
  RunRecord r;
  r.id = s.text(0);
  r.study_id = s.text(1);
  r.ordinal = static_cast<int>(s.int64(2));
  r.size_span = s.real(3);
  r.seed = seed_from_sql(s.int64(4));
  r.name = s.text(5);
  r.params_hash = s.text(6);
  r.params_text = s.text(7);
  r.state = parse_run_state(s.text(8));
  r.attempts = static_cast<int>(s.int64(9));
  r.max_attempts = static_cast<int>(s.int64(10));
  r.lease_owner = s.optional_text(11);
  r.lease_expires_at = s.optional_int64(12);
  r.last_heartbeat_at = s.optional_int64(13);
  r.progress_strain = s.is_null(14) ? 0.0 : s.real(14);
  r.last_error = s.optional_text(15);
  r.reused_from = s.optional_text(16);
  r.created_at = s.int64(17);
  r.started_at = s.optional_int64(18);
  r.finished_at = s.optional_int64(19);
  return r;
}

StudySummary read_study_summary(const Statement& s) {
  StudySummary out;
  out.id = s.text(0);
  out.request_id = s.optional_text(1).value_or("");
  out.name = s.text(2);
  out.created_at = s.int64(3);
  out.cancel_requested = s.int64(4) != 0;
  out.runs.queued = s.int64(5);
  out.runs.running = s.int64(6);
  out.runs.succeeded = s.int64(7);
  out.runs.failed = s.int64(8);
  out.runs.cancelled = s.int64(9);
  out.state = parse_run_state(s.text(10));
  return out;
}

RunResult read_result(const Statement& s, int first) {
  RunResult r;
  int c = first;
  for (MeanStd* m : {&r.solid_fraction, &r.q_over_p, &r.p, &r.coordination, &r.floating_fraction}) {
    m->mean = s.real(c++);
    m->std = s.real(c++);
  }
  r.from_strain = s.real(c++);
  r.rows = static_cast<int>(s.int64(c++));
  r.result_json = s.text(c);
  return r;
}

void require_lease(Database& db, const std::string& run_id, const std::string& worker_id,
                   std::int64_t now_ms) {
  require_nonempty("worker_id", worker_id);
  auto q = db.query("SELECT state, lease_owner, lease_expires_at FROM runs WHERE id = ?", run_id);
  if (!q->step()) throw NotFound("no run with id \"" + run_id + "\"");
  const std::string state = q->text(0);
  const auto owner = q->optional_text(1);
  const auto expires = q->optional_int64(2);
  if (state != "RUNNING") {
    throw LeaseLost("run " + run_id + " is " + state + ", not leased to worker " + worker_id);
  }
  if (owner != worker_id) {
    throw LeaseLost("run " + run_id + " is leased to worker " + owner.value_or("?") +
                    ", not to worker " + worker_id);
  }
  if (!expires || *expires <= now_ms) {
    throw LeaseLost("the lease of worker " + worker_id + " on run " + run_id + " expired at " +
                    std::to_string(expires.value_or(0)) + " ms (now " + std::to_string(now_ms) +
                    " ms)");
  }
}

std::string shape_case_of(std::string_view params_text) {
  constexpr std::string_view kKey = "shape_case=";
  std::size_t at = 0;
  while (at < params_text.size()) {
    const std::size_t end = std::min(params_text.find('\n', at), params_text.size());
    const std::string_view line = params_text.substr(at, end - at);
    if (line.starts_with(kKey)) return std::string(line.substr(kKey.size()));
    at = end + 1;
  }
  return {};
}

}  // namespace detail

Store::Store(const std::filesystem::path& path, const StoreOptions& options)
    : db_(path, OpenOptions{options.busy_timeout_ms}), rng_(seed_rng()) {
  migrate(db_);
  // A second connection for the reads. An in-memory database is private to its connection, so
  // there the reads share the writer's.
  if (path != ":memory:") {
    reader_ = std::make_unique<Database>(path, OpenOptions{options.busy_timeout_ms});
    reader_->exec("PRAGMA query_only = ON");
  }
}

Store::~Store() = default;

std::string Store::new_id(const char* prefix) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%s-%016llx", prefix, static_cast<unsigned long long>(rng_()));
  return buf;
}

bool Store::run_exists(Database& db, const std::string& run_id) {
  auto q = db.query("SELECT 1 FROM runs WHERE id = ?", run_id);
  return q->step();
}

namespace {

std::int64_t steady_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

Store::WriteLock::WriteLock(Store& store) : store_(store), lock_(store.mutex_) {
  store_.write_since_ms_.store(steady_ms(), std::memory_order_relaxed);
}

Store::WriteLock::~WriteLock() {
  store_.write_since_ms_.store(0, std::memory_order_relaxed);
}

Store::ReadAccess Store::read_access() {
  if (reader_) return {std::unique_lock(read_mutex_), *reader_};
  return {std::unique_lock(mutex_), db_};
}

std::int64_t Store::write_held_ms() const {
  const std::int64_t since = write_since_ms_.load(std::memory_order_relaxed);
  return since == 0 ? 0 : std::max<std::int64_t>(steady_ms() - since, 0);
}

void Store::register_worker(const std::string& worker_id, const std::string& host, int slots,
                            std::int64_t now_ms) {
  detail::require_nonempty("worker_id", worker_id);
  detail::require_positive("slots", slots);
  const WriteLock lock(*this);
  db_.query(
         "INSERT INTO workers (id, host, slots, registered_at, last_seen) VALUES (?1, ?2, ?3, "
         "?4, ?4) ON CONFLICT (id) DO UPDATE SET host = excluded.host, slots = excluded.slots, "
         "last_seen = excluded.last_seen",
         worker_id, host, slots, now_ms)
      ->run();
  spdlog::info("worker {} registered (host {}, {} slots)", worker_id, host, slots);
}

std::vector<WorkerRecord> Store::list_workers() {
  ReadAccess read = read_access();
  Database& db = read.db;
  std::vector<WorkerRecord> out;
  auto q = db.query("SELECT id, host, slots, registered_at, last_seen FROM workers ORDER BY id");
  while (q->step()) {
    out.push_back(
        {q->text(0), q->text(1), static_cast<int>(q->int64(2)), q->int64(3), q->int64(4)});
  }
  return out;
}

RunCounts Store::count_runs_by_state() {
  ReadAccess read = read_access();
  Database& db = read.db;
  // The per-study counters, not the runs: one row per study instead of one per run.
  auto q = db.query(
      "SELECT coalesce(sum(n_queued), 0), coalesce(sum(n_running), 0), "
      "coalesce(sum(n_succeeded), 0), coalesce(sum(n_failed), 0), "
      "coalesce(sum(n_cancelled), 0) FROM studies");
  RunCounts c;
  if (q->step()) {
    c.queued = q->int64(0);
    c.running = q->int64(1);
    c.succeeded = q->int64(2);
    c.failed = q->int64(3);
    c.cancelled = q->int64(4);
  }
  return c;
}

}  // namespace granular::db

namespace granular::db {

StoreGauges Store::gauges(std::int64_t now_ms, std::int64_t expiring_ms, std::int64_t seen_ms) {
  ReadAccess read = read_access();
  Database& db = read.db;
  Transaction tx(db, TxMode::Deferred);  // one snapshot for every number
  StoreGauges g;
  {
    auto q = db.query("SELECT state, count(*) FROM studies GROUP BY state");
    while (q->step()) {
      const std::string state = q->text(0);
      const std::int64_t n = q->int64(1);
      if (state == "QUEUED")
        g.studies_queued = n;
      else if (state == "RUNNING")
        g.studies_running = n;
      else if (state == "SUCCEEDED")
        g.studies_succeeded = n;
      else if (state == "FAILED")
        g.studies_failed = n;
      else if (state == "CANCELLED")
        g.studies_cancelled = n;
    }
  }
  {
    auto q = db.query(
        "SELECT coalesce(sum(n_queued), 0), coalesce(sum(n_running), 0), "
        "coalesce(sum(n_succeeded), 0), coalesce(sum(n_failed), 0), "
        "coalesce(sum(n_cancelled), 0) FROM studies");
    if (q->step()) {
      g.runs.queued = q->int64(0);
      g.runs.running = q->int64(1);
      g.runs.succeeded = q->int64(2);
      g.runs.failed = q->int64(3);
      g.runs.cancelled = q->int64(4);
    }
  }
  const auto one = [&](const char* sql, std::int64_t& out, auto... args) {
    auto q = db.query(sql, args...);
    if (q->step()) out = q->int64(0);
  };
  one("SELECT count(*) FROM runs r JOIN studies s ON s.id = r.study_id WHERE r.state = 'QUEUED' "
      "AND r.reused_from IS NULL AND s.cancel_requested = 0",
      g.claimable);
  one("SELECT count(*) FROM runs WHERE state = 'RUNNING' AND lease_expires_at < ?",
      g.leases_expiring, now_ms + expiring_ms);
  one("SELECT count(*) FROM workers WHERE last_seen >= ?", g.workers_seen, now_ms - seen_ms);
  one("SELECT count(*) FROM workers", g.workers_known);
  one("SELECT count(*) FROM artifacts", g.artifacts);
  one("SELECT coalesce(sum(size), 0) FROM artifacts", g.artifact_bytes);
  tx.commit();
  return g;
}

}  // namespace granular::db
