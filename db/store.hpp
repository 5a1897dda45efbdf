// The server's store: studies, the run queue (claims, leases, heartbeats), time series,
// results, artifacts and workers, in one SQLite file (schema and semantics: docs/store.md).
//
// Thread safety: one Store may be shared by threads. The methods that write lock the writer's
// connection; the methods that only read (get_*, list_*, series, result, results_of_study,
// count_runs_by_state, gauges, find_run_by_name) have a connection of their own: in WAL mode a
// reader sees the last committed state and never waits for a writer, so a submit of 100 000 runs
// does not hold up lists and lookups. Several Stores, in threads or processes, may also open the
// same file: every write is one BEGIN IMMEDIATE transaction, so SQLite's file lock serialises
// them and a run is claimed by exactly one of them.
//
// Errors: std::invalid_argument for a bad argument (naming it), db::NotFound for an unknown
// id, db::LeaseLost when a worker writes to a run it no longer holds, db::Conflict for a
// request that contradicts the stored state, db::Error for SQLite failures (db/errors.hpp).
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "db/database.hpp"
#include "db/types.hpp"

namespace granular::db {

struct StoreOptions {
  int busy_timeout_ms = 5000;
};

class Store {
 public:
  // Opens (creating when missing) and migrates the file. Throws SchemaMismatch for a file of a
  // newer build or another application, db::Error when it cannot be opened.
  explicit Store(const std::filesystem::path& path, const StoreOptions& options = {});
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  // ---- studies ---------------------------------------------------------------------------

  // One transaction. A known non-empty request_id returns that study (existed = true) and
  // creates nothing; the same request_id with another study_json is a Conflict. A run whose
  // params_hash matches a SUCCEEDED run is created SUCCEEDED with its result copied; one that
  // matches a run in flight (QUEUED or RUNNING) waits for it (docs/store.md).
  SubmitOutcome submit_study(const NewStudy& study, std::int64_t now_ms);

  std::optional<StudyRecord> get_study(const std::string& study_id);
  // Newest first (created_at, then id, descending). Filter keys: state, name.
  Page<StudySummary> list_studies(const ListQuery& query);

  // Sets the cancel flag (again is fine); QUEUED runs become CANCELLED now, RUNNING ones when
  // their worker next heartbeats or reports run_cancelled. Returns the runs cancelled now.
  int cancel_study(const std::string& study_id, std::int64_t now_ms);

  // ---- runs ------------------------------------------------------------------------------

  std::optional<RunRecord> get_run(const std::string& run_id);
  // In ordinal order. Filter keys: state, name. NotFound for an unknown study.
  Page<RunRecord> list_runs(const std::string& study_id, const ListQuery& query);
  // The first run of that name in ordinal order.
  std::optional<RunRecord> find_run_by_name(const std::string& study_id, const std::string& name);
  // Runs per state over every study.
  RunCounts count_runs_by_state();
  // The gauges of the server's metrics, in one read transaction: leases ending before
  // now + expiring_ms, workers last seen after now - seen_ms.
  StoreGauges gauges(std::int64_t now_ms, std::int64_t expiring_ms, std::int64_t seen_ms);
  // Leases expired (by the sweeper or by a claim) since this Store was opened.
  std::int64_t leases_expired_total() const { return leases_expired_.load(); }

  // ---- workers and the queue ---------------------------------------------------------------

  // Creates or updates the worker (host, slots, last_seen).
  void register_worker(const std::string& worker_id, const std::string& host, int slots,
                       std::int64_t now_ms);
  std::vector<WorkerRecord> list_workers();

  // Expires leases (as expire_leases), then takes the oldest claimable QUEUED run of a study
  // that is not cancelled: RUNNING, attempts + 1, leased to the worker until now + lease_ms.
  // nullopt when none is left.
  std::optional<Lease> claim_run(const std::string& worker_id, std::int64_t lease_ms,
                                 std::int64_t now_ms);

  // Every RUNNING run whose lease ended (lease_expires_at <= now) goes back to QUEUED when it
  // has attempts left, else FAILED with last_error "lease expired after N attempts: <previous
  // error or 'worker lost'>"; in a cancelled study it becomes CANCELLED. Returns how many.
  int expire_leases(std::int64_t now_ms);

  // For a server that starts again: every RUNNING run's lease is extended to at least
  // now + lease_ms, expired or not, so that workers that kept computing while nobody could
  // take their heartbeats keep their runs. Call it before any claim, heartbeat or expiry.
  // Returns how many leases were extended.
  int extend_running_leases(std::int64_t lease_ms, std::int64_t now_ms);

  // Extends the lease to now + lease_ms and records progress, when the worker still holds it.
  // lease_ok = false when it does not (another owner, expired, no longer RUNNING). When the
  // study is cancelled the run becomes CANCELLED here and the reply says cancel (lease_ok
  // false). NotFound for an unknown run.
  HeartbeatReply heartbeat(const std::string& run_id, const std::string& worker_id,
                           std::int64_t lease_ms, double progress_strain, std::int64_t now_ms);

  // Writes the rows in one transaction, replacing rows of the same step (a retried upload or a
  // resumed run never duplicates one). Throws LeaseLost unless the worker holds the lease.
  void append_metrics(const std::string& run_id, const std::string& worker_id,
                      std::span<const MetricRow> rows, std::int64_t now_ms);

  // RUNNING -> SUCCEEDED with its results row; the runs waiting on it succeed with a copy.
  // Throws LeaseLost unless the worker holds the lease.
  void complete_run(const std::string& run_id, const std::string& worker_id,
                    const RunResult& result, std::int64_t now_ms);

  // Records the error; back to QUEUED when attempts are left, else FAILED (CANCELLED in a
  // cancelled study). Returns the new state. Throws LeaseLost unless the worker holds it.
  // `permanent`: FAILED now whatever the attempts left (a deterministic failure).
  RunState fail_run(const std::string& run_id, const std::string& worker_id,
                    const std::string& error, std::int64_t now_ms, bool permanent = false);

  // The worker stopped the run because its study is cancelled. Returns false when the run was
  // CANCELLED already (by heartbeat). LeaseLost when the worker does not hold it, Conflict when
  // the study is not cancelled.
  bool run_cancelled(const std::string& run_id, const std::string& worker_id, std::int64_t now_ms);

  // ---- artifacts, series, results ----------------------------------------------------------

  // Records (replacing the same kind) a file of the run. NotFound for an unknown run.
  void put_artifact(const std::string& run_id, const std::string& kind, const std::string& path,
                    std::int64_t size, const std::string& sha256, std::int64_t now_ms);
  std::optional<Artifact> get_artifact(const std::string& run_id, const std::string& kind);
  std::vector<Artifact> list_artifacts(const std::string& run_id);

  // Rows with step >= from_step, by step, at most `limit` (> 0). A run that reused another's
  // result reads that run's series. NotFound for an unknown run.
  std::vector<MetricRow> series(const std::string& run_id, std::int64_t from_step = 0,
                                int limit = 100000);
  // nullopt until the run succeeded. NotFound for an unknown run.
  std::optional<RunResult> result(const std::string& run_id);
  // Every run of the study in ordinal order, with its result when it has one.
  std::vector<StudyResultRow> results_of_study(const std::string& study_id);

  const std::filesystem::path& path() const { return db_.path(); }

  // How long the write in progress has held the writer's connection (waiting for SQLite's file
  // lock included), in milliseconds; 0 when no write is in progress. Lock-free: the server's
  // health check reads it while the store is stuck (server/main.cpp).
  std::int64_t write_held_ms() const;

 private:
  std::string new_id(const char* prefix);
  int expire_leases_locked(std::int64_t now_ms);
  void complete_waiters_locked(const std::string& run_id, std::int64_t now_ms);
  void copy_result_locked(const std::string& from_run, const std::string& to_run,
                          std::int64_t now_ms);
  static bool run_exists(Database& db, const std::string& run_id);

  // The writer's lock, noting since when it is held (write_held_ms).
  class WriteLock {
   public:
    explicit WriteLock(Store& store);
    ~WriteLock();
    WriteLock(const WriteLock&) = delete;
    WriteLock& operator=(const WriteLock&) = delete;

   private:
    Store& store_;
    std::lock_guard<std::mutex> lock_;
  };
  // The reader's connection, locked (the writer's for an in-memory database).
  struct ReadAccess {
    std::unique_lock<std::mutex> lock;
    Database& db;
  };
  ReadAccess read_access();

  std::mutex mutex_;
  Database db_;
  std::mutex read_mutex_;
  std::unique_ptr<Database> reader_;
  std::atomic<std::int64_t> write_since_ms_{0};
  std::atomic<std::int64_t> leases_expired_{0};
  std::mt19937_64 rng_;
};

}  // namespace granular::db
