// The run queue: claims, leases, heartbeats, expiry, and the ends of a run (complete, fail,
// cancelled). Every method is one BEGIN IMMEDIATE transaction, so concurrent connections see
// each transition whole and a run has at most one lease holder.
#include <spdlog/spdlog.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "db/errors.hpp"
#include "db/store.hpp"
#include "db/store_internal.hpp"

namespace granular::db {

namespace {

// A week: longer leases are a unit mistake (seconds for milliseconds), and would overflow
// nothing but would hide a lost worker for ages.
constexpr std::int64_t kMaxLeaseMs = 7LL * 24 * 3600 * 1000;

void check_lease_ms(std::int64_t lease_ms) {
  if (lease_ms <= 0 || lease_ms > kMaxLeaseMs) {
    throw std::invalid_argument("lease_ms must be in (0, " + std::to_string(kMaxLeaseMs) +
                                "], got " + std::to_string(lease_ms));
  }
}

// Ends the lease of a RUNNING run. error: NULL keeps last_error. finished_at: NULL when the
// run goes back to the queue.
void end_lease(Database& db, const std::string& run_id, RunState state,
               const std::optional<std::string>& error, std::optional<std::int64_t> finished_at) {
  db.query(
        "UPDATE runs SET state = ?, lease_owner = NULL, lease_expires_at = NULL, "
        "last_error = coalesce(?, last_error), finished_at = ? WHERE id = ?",
        to_string(state), error, finished_at, run_id)
      ->run();
}

}  // namespace

int Store::expire_leases(std::int64_t now_ms) {
  const WriteLock lock(*this);
  Transaction tx(db_, TxMode::Immediate);
  const int n = expire_leases_locked(now_ms);
  tx.commit();
  leases_expired_ += n;  // counted once committed: a rolled-back expiry happens again later
  return n;
}

int Store::expire_leases_locked(std::int64_t now_ms) {
  struct Expired {
    std::string id, owner;
    int attempts, max_attempts;
    std::optional<std::string> last_error;
    bool cancelled;
  };
  std::vector<Expired> expired;
  {
    auto q = db_.query(
        "SELECT r.id, r.lease_owner, r.attempts, r.max_attempts, r.last_error, "
        "s.cancel_requested FROM runs r JOIN studies s ON s.id = r.study_id "
        "WHERE r.state = 'RUNNING' AND r.lease_expires_at <= ?",
        now_ms);
    while (q->step()) {
      expired.push_back({q->text(0), q->text(1), static_cast<int>(q->int64(2)),
                         static_cast<int>(q->int64(3)), q->optional_text(4), q->int64(5) != 0});
    }
  }
  for (const Expired& e : expired) {
    if (e.cancelled) {
      end_lease(db_, e.id, RunState::Cancelled, std::nullopt, now_ms);
      spdlog::info("run {}: lease of worker {} expired; study cancelled, run CANCELLED", e.id,
                   e.owner);
    } else if (e.attempts < e.max_attempts) {
      end_lease(db_, e.id, RunState::Queued, std::nullopt, std::nullopt);
      spdlog::warn("run {}: lease of worker {} expired on attempt {}/{}; requeued", e.id, e.owner,
                   e.attempts, e.max_attempts);
    } else {
      const std::string error = "lease expired after " + std::to_string(e.attempts) +
                                " attempts: " + e.last_error.value_or("worker lost");
      end_lease(db_, e.id, RunState::Failed, error, now_ms);
      spdlog::warn("run {}: lease of worker {} expired on the last attempt; FAILED", e.id, e.owner);
    }
  }
  return static_cast<int>(expired.size());
}

std::optional<Lease> Store::claim_run(const std::string& worker_id, std::int64_t lease_ms,
                                      std::int64_t now_ms) {
  detail::require_nonempty("worker_id", worker_id);
  check_lease_ms(lease_ms);
  const WriteLock lock(*this);
  Transaction tx(db_, TxMode::Immediate);
  const int expired = expire_leases_locked(now_ms);
  // Heard from, whether or not there is work: an idle worker polling is connected.
  db_.query("UPDATE workers SET last_seen = ? WHERE id = ?", now_ms, worker_id)->run();

  Lease lease;
  {
    // A waiting run (reused_from set) is not claimable: its result comes from the run it waits
    // for. started_at keeps the first claim.
    auto q = db_.query(
        "UPDATE runs SET state = 'RUNNING', attempts = attempts + 1, lease_owner = ?1, "
        "lease_expires_at = ?2, last_heartbeat_at = ?3, started_at = coalesce(started_at, ?3) "
        "WHERE rowid = (SELECT r.rowid FROM runs r JOIN studies s ON s.id = r.study_id "
        "WHERE r.state = 'QUEUED' AND r.reused_from IS NULL AND s.cancel_requested = 0 "
        "ORDER BY r.created_at, r.rowid LIMIT 1) "
        "RETURNING id, study_id, name, params_hash, params_text, size_span, seed, attempts, "
        "max_attempts, lease_expires_at",
        worker_id, now_ms + lease_ms, now_ms);
    if (!q->step()) {
      tx.commit();  // the expiries above
      leases_expired_ += expired;
      return std::nullopt;
    }
    lease.run_id = q->text(0);
    lease.study_id = q->text(1);
    lease.name = q->text(2);
    lease.params_hash = q->text(3);
    lease.params_text = q->text(4);
    lease.size_span = q->real(5);
    lease.seed = detail::seed_from_sql(q->int64(6));
    lease.attempt = static_cast<int>(q->int64(7));
    lease.max_attempts = static_cast<int>(q->int64(8));
    lease.lease_expires_at = q->int64(9);
    q->run();
  }
  {
    auto q = db_.query("SELECT study_json FROM study_texts WHERE study_id = ?", lease.study_id);
    if (q->step()) lease.study_json = q->text(0);
  }
  {
    auto q = db_.query(
        "SELECT run_id, kind, path, size, sha256, created_at FROM artifacts "
        "WHERE run_id = ? AND kind = 'checkpoint'",
        lease.run_id);
    if (q->step()) {
      lease.checkpoint =
          Artifact{q->text(0), q->text(1), q->text(2), q->int64(3), q->text(4), q->int64(5)};
    }
  }
  tx.commit();
  leases_expired_ += expired;
  spdlog::debug("run {} ({}) leased to worker {}, attempt {}/{}{}", lease.run_id, lease.name,
                worker_id, lease.attempt, lease.max_attempts,
                lease.checkpoint ? ", resuming from a checkpoint" : "");
  return lease;
}

int Store::extend_running_leases(std::int64_t lease_ms, std::int64_t now_ms) {
  check_lease_ms(lease_ms);
  const WriteLock lock(*this);
  Transaction tx(db_, TxMode::Immediate);
  db_.query("UPDATE runs SET lease_expires_at = max(lease_expires_at, ?) WHERE state = 'RUNNING'",
            now_ms + lease_ms)
      ->run();
  const auto n = static_cast<int>(db_.changes());
  tx.commit();
  if (n > 0) spdlog::info("{} running leases extended to at least {} ms", n, now_ms + lease_ms);
  return n;
}

HeartbeatReply Store::heartbeat(const std::string& run_id, const std::string& worker_id,
                                std::int64_t lease_ms, double progress_strain,
                                std::int64_t now_ms) {
  detail::require_nonempty("worker_id", worker_id);
  check_lease_ms(lease_ms);
  if (!std::isfinite(progress_strain)) {
    throw std::invalid_argument("progress_strain must be finite, got " +
                                std::to_string(progress_strain));
  }
  const WriteLock lock(*this);
  Transaction tx(db_, TxMode::Immediate);
  // A lease that ended is lost for good, even if nobody claimed the run since: the claim path
  // would requeue it the same way, so both agree on who holds what.
  const int expired = expire_leases_locked(now_ms);

  HeartbeatReply reply;
  bool owned = false;
  {
    auto q = db_.query(
        "SELECT r.state, r.lease_owner, s.cancel_requested FROM runs r "
        "JOIN studies s ON s.id = r.study_id WHERE r.id = ?",
        run_id);
    if (!q->step()) throw NotFound("no run with id \"" + run_id + "\"");
    owned = q->text(0) == "RUNNING" && q->optional_text(1) == worker_id;
    reply.cancel = q->int64(2) != 0;
  }
  if (owned && reply.cancel) {
    end_lease(db_, run_id, RunState::Cancelled, std::nullopt, now_ms);
    db_.query("UPDATE runs SET progress_strain = ?, last_heartbeat_at = ? WHERE id = ?",
              progress_strain, now_ms, run_id)
        ->run();
    spdlog::info("run {}: CANCELLED at the heartbeat of worker {}", run_id, worker_id);
  } else if (owned) {
    reply.lease_ok = true;
    reply.lease_expires_at = now_ms + lease_ms;
    db_.query(
           "UPDATE runs SET lease_expires_at = ?, last_heartbeat_at = ?, progress_strain = ? "
           "WHERE id = ?",
           reply.lease_expires_at, now_ms, progress_strain, run_id)
        ->run();
  } else {
    spdlog::debug("run {}: heartbeat of worker {} refused, lease lost", run_id, worker_id);
  }
  db_.query("UPDATE workers SET last_seen = ? WHERE id = ?", now_ms, worker_id)->run();
  tx.commit();
  leases_expired_ += expired;
  return reply;
}

void Store::complete_run(const std::string& run_id, const std::string& worker_id,
                         const RunResult& result, std::int64_t now_ms) {
  detail::require_nonempty("result_json", result.result_json);
  if (result.rows < 0) {
    throw std::invalid_argument("rows must be >= 0, got " + std::to_string(result.rows));
  }
  const WriteLock lock(*this);
  Transaction tx(db_, TxMode::Immediate);
  detail::require_lease(db_, run_id, worker_id, now_ms);
  db_.query(
         "INSERT OR REPLACE INTO results (run_id, solid_fraction_mean, solid_fraction_std, "
         "q_over_p_mean, q_over_p_std, p_mean, p_std, coordination_mean, coordination_std, "
         "floating_fraction_mean, floating_fraction_std, from_strain, steady_rows, result_json, "
         "created_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
         run_id, result.solid_fraction.mean, result.solid_fraction.std, result.q_over_p.mean,
         result.q_over_p.std, result.p.mean, result.p.std, result.coordination.mean,
         result.coordination.std, result.floating_fraction.mean, result.floating_fraction.std,
         result.from_strain, result.rows, result.result_json, now_ms)
      ->run();
  end_lease(db_, run_id, RunState::Succeeded, std::nullopt, now_ms);
  complete_waiters_locked(run_id, now_ms);
  tx.commit();
  spdlog::debug("run {} SUCCEEDED (worker {})", run_id, worker_id);
}

void Store::complete_waiters_locked(const std::string& run_id, std::int64_t now_ms) {
  std::vector<std::string> waiters;
  {
    auto q = db_.query("SELECT id FROM runs WHERE reused_from = ? AND state = 'QUEUED'", run_id);
    while (q->step())
      waiters.push_back(q->text(0));
  }
  for (const std::string& id : waiters) {
    db_.query(
           "UPDATE runs SET state = 'SUCCEEDED', finished_at = ?1, progress_strain = (SELECT "
           "progress_strain FROM runs WHERE id = ?2) WHERE id = ?3",
           now_ms, run_id, id)
        ->run();
    copy_result_locked(run_id, id, now_ms);
    spdlog::info("run {} SUCCEEDED with the result of identical run {}", id, run_id);
  }
}

RunState Store::fail_run(const std::string& run_id, const std::string& worker_id,
                         const std::string& error, std::int64_t now_ms, bool permanent) {
  detail::require_nonempty("error", error);
  const WriteLock lock(*this);
  Transaction tx(db_, TxMode::Immediate);
  detail::require_lease(db_, run_id, worker_id, now_ms);
  int attempts = 0, max_attempts = 0;
  bool cancelled = false;
  {
    auto q = db_.query(
        "SELECT r.attempts, r.max_attempts, s.cancel_requested FROM runs r "
        "JOIN studies s ON s.id = r.study_id WHERE r.id = ?",
        run_id);
    q->step();
    attempts = static_cast<int>(q->int64(0));
    max_attempts = static_cast<int>(q->int64(1));
    cancelled = q->int64(2) != 0;
  }
  const RunState state = cancelled                               ? RunState::Cancelled
                         : !permanent && attempts < max_attempts ? RunState::Queued
                                                                 : RunState::Failed;
  end_lease(db_, run_id, state, error,
            state == RunState::Queued ? std::nullopt : std::optional<std::int64_t>(now_ms));
  tx.commit();
  spdlog::warn("run {} failed on attempt {}/{} (worker {}): {}; now {}", run_id, attempts,
               max_attempts, worker_id, error, to_string(state));
  return state;
}

bool Store::run_cancelled(const std::string& run_id, const std::string& worker_id,
                          std::int64_t now_ms) {
  detail::require_nonempty("worker_id", worker_id);
  const WriteLock lock(*this);
  Transaction tx(db_, TxMode::Immediate);
  bool study_cancelled = false;
  {
    auto q = db_.query(
        "SELECT r.state, s.cancel_requested FROM runs r JOIN studies s ON s.id = r.study_id "
        "WHERE r.id = ?",
        run_id);
    if (!q->step()) throw NotFound("no run with id \"" + run_id + "\"");
    // Already cancelled by a heartbeat: the report only confirms it.
    if (q->text(0) == "CANCELLED") return false;
    study_cancelled = q->int64(1) != 0;
  }
  detail::require_lease(db_, run_id, worker_id, now_ms);
  if (!study_cancelled) {
    throw Conflict("run " + run_id + " reported cancelled by worker " + worker_id +
                   ", but its study is not cancelled");
  }
  end_lease(db_, run_id, RunState::Cancelled, std::nullopt, now_ms);
  tx.commit();
  spdlog::info("run {} CANCELLED by worker {}", run_id, worker_id);
  return true;
}

}  // namespace granular::db
