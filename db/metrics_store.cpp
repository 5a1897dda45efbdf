// What runs produce: time series, results and artifacts.
#include <stdexcept>

#include "db/errors.hpp"
#include "db/store.hpp"
#include "db/store_internal.hpp"

namespace granular::db {

namespace {

bool is_sha256(const std::string& s) {
  if (s.size() != 64) return false;
  for (char c : s) {
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  }
  return true;
}

Artifact read_artifact(const Statement& s) {
  return Artifact{s.text(0), s.text(1), s.text(2), s.int64(3), s.text(4), s.int64(5)};
}

constexpr std::string_view kArtifactColumns = "run_id, kind, path, size, sha256, created_at";

}  // namespace

void Store::append_metrics(const std::string& run_id, const std::string& worker_id,
                           std::span<const MetricRow> rows, std::int64_t now_ms) {
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (rows[i].step < 0) {
      throw std::invalid_argument("rows[" + std::to_string(i) + "].step must be >= 0, got " +
                                  std::to_string(rows[i].step));
    }
  }
  const WriteLock lock(*this);
  Transaction tx(db_, TxMode::Immediate);
  detail::require_lease(db_, run_id, worker_id, now_ms);
  Statement& insert = db_.cached(
      "INSERT OR REPLACE INTO metrics (run_id, step, strain, time, solid_fraction, sxx, syy, "
      "sxy, p, q, q_over_p, coordination, floating_fraction, wall_normal, wall_shear, "
      "nlgs_iterations, nlgs_residual, max_penetration, kinetic_energy, balance_yy, "
      "balance_xy, unbalanced_mean, unbalanced_max, capped_fraction) "
      "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  for (const MetricRow& r : rows) {
    Query q(insert);
    q->bind_all(run_id, r.step, r.strain, r.time, r.solid_fraction, r.sxx, r.syy, r.sxy, r.p, r.q,
                r.q_over_p, r.coordination, r.floating_fraction, r.wall_normal, r.wall_shear,
                r.nlgs_iterations, r.nlgs_residual, r.max_penetration, r.kinetic_energy,
                r.balance_yy, r.balance_xy, r.unbalanced_mean, r.unbalanced_max, r.capped_fraction);
    q->run();
  }
  tx.commit();
}

std::vector<MetricRow> Store::series(const std::string& run_id, std::int64_t from_step, int limit) {
  detail::require_positive("limit", limit);
  ReadAccess read = read_access();
  Database& db = read.db;
  Transaction tx(db, TxMode::Deferred);
  std::string source;
  {
    // A copy (or a run waiting for an identical one) has no rows of its own.
    auto q = db.query("SELECT coalesce(reused_from, id) FROM runs WHERE id = ?", run_id);
    if (!q->step()) throw NotFound("no run with id \"" + run_id + "\"");
    source = q->text(0);
  }
  std::vector<MetricRow> out;
  {
    auto q = db.query(
        "SELECT step, strain, time, solid_fraction, sxx, syy, sxy, p, q, q_over_p, "
        "coordination, floating_fraction, wall_normal, wall_shear, nlgs_iterations, "
        "nlgs_residual, max_penetration, kinetic_energy, balance_yy, balance_xy, "
        "unbalanced_mean, unbalanced_max, capped_fraction FROM metrics "
        "WHERE run_id = ? AND step >= ? ORDER BY step LIMIT ?",
        source, from_step, limit);
    while (q->step()) {
      MetricRow r;
      int c = 0;
      r.step = q->int64(c++);
      for (double* v :
           {&r.strain, &r.time, &r.solid_fraction, &r.sxx, &r.syy, &r.sxy, &r.p, &r.q, &r.q_over_p,
            &r.coordination, &r.floating_fraction, &r.wall_normal, &r.wall_shear}) {
        *v = q->real(c++);
      }
      r.nlgs_iterations = static_cast<int>(q->int64(c++));
      for (double* v : {&r.nlgs_residual, &r.max_penetration, &r.kinetic_energy, &r.balance_yy,
                        &r.balance_xy, &r.unbalanced_mean, &r.unbalanced_max, &r.capped_fraction}) {
        *v = q->real(c++);
      }
      out.push_back(r);
    }
  }
  tx.commit();
  return out;
}

std::optional<RunResult> Store::result(const std::string& run_id) {
  ReadAccess read = read_access();
  Database& db = read.db;
  Transaction tx(db, TxMode::Deferred);
  if (!run_exists(db, run_id)) throw NotFound("no run with id \"" + run_id + "\"");
  std::optional<RunResult> out;
  {
    static const std::string sql =
        "SELECT " + std::string(detail::kResultColumns) + " FROM results res WHERE res.run_id = ?";
    auto q = db.query(sql, run_id);
    if (q->step()) out = detail::read_result(*q, 0);
  }
  tx.commit();
  return out;
}

std::vector<StudyResultRow> Store::results_of_study(const std::string& study_id) {
  ReadAccess read = read_access();
  Database& db = read.db;
  Transaction tx(db, TxMode::Deferred);
  {
    auto q = db.query("SELECT 1 FROM studies WHERE id = ?", study_id);
    if (!q->step()) throw NotFound("no study with id \"" + study_id + "\"");
  }
  std::vector<StudyResultRow> out;
  {
    static const std::string sql =
        "SELECT r.id, r.name, r.params_text, r.size_span, r.seed, r.state, r.reused_from, "
        "res.run_id IS NOT NULL, " +
        std::string(detail::kResultColumns) +
        " FROM runs r LEFT JOIN results res ON res.run_id = r.id WHERE r.study_id = ? "
        "ORDER BY r.ordinal";
    auto q = db.query(sql, study_id);
    while (q->step()) {
      StudyResultRow row;
      row.run_id = q->text(0);
      row.name = q->text(1);
      row.shape_case = detail::shape_case_of(q->text(2));
      row.size_span = q->real(3);
      row.seed = detail::seed_from_sql(q->int64(4));
      row.state = parse_run_state(q->text(5));
      row.reused_from = q->optional_text(6);
      if (q->int64(7) != 0) row.result = detail::read_result(*q, 8);
      out.push_back(std::move(row));
    }
  }
  tx.commit();
  return out;
}

void Store::copy_result_locked(const std::string& from_run, const std::string& to_run,
                               std::int64_t now_ms) {
  db_.query(
         "INSERT OR REPLACE INTO results (run_id, solid_fraction_mean, solid_fraction_std, "
         "q_over_p_mean, q_over_p_std, p_mean, p_std, coordination_mean, coordination_std, "
         "floating_fraction_mean, floating_fraction_std, from_strain, steady_rows, result_json, "
         "created_at) SELECT ?1, solid_fraction_mean, solid_fraction_std, q_over_p_mean, "
         "q_over_p_std, p_mean, p_std, coordination_mean, coordination_std, "
         "floating_fraction_mean, floating_fraction_std, from_strain, steady_rows, result_json, "
         "?2 FROM results WHERE run_id = ?3",
         to_run, now_ms, from_run)
      ->run();
  if (db_.changes() != 1) {
    throw Error("run " + from_run + " is SUCCEEDED but has no result to copy to run " + to_run);
  }
  // The archive and other outputs are shared; a checkpoint only serves to resume its own run.
  db_.query(
         "INSERT OR REPLACE INTO artifacts (run_id, kind, path, size, sha256, created_at) "
         "SELECT ?1, kind, path, size, sha256, created_at FROM artifacts "
         "WHERE run_id = ?2 AND kind <> 'checkpoint'",
         to_run, from_run)
      ->run();
}

void Store::put_artifact(const std::string& run_id, const std::string& kind,
                         const std::string& path, std::int64_t size, const std::string& sha256,
                         std::int64_t now_ms) {
  detail::require_nonempty("kind", kind);
  detail::require_nonempty("path", path);
  if (size < 0) throw std::invalid_argument("size must be >= 0, got " + std::to_string(size));
  if (!is_sha256(sha256)) {
    throw std::invalid_argument("sha256 must be 64 lowercase hex digits, got \"" + sha256 + "\"");
  }
  const WriteLock lock(*this);
  Transaction tx(db_, TxMode::Immediate);
  if (!run_exists(db_, run_id)) throw NotFound("no run with id \"" + run_id + "\"");
  db_.query(
         "INSERT OR REPLACE INTO artifacts (run_id, kind, path, size, sha256, created_at) "
         "VALUES (?, ?, ?, ?, ?, ?)",
         run_id, kind, path, size, sha256, now_ms)
      ->run();
  tx.commit();
}

std::optional<Artifact> Store::get_artifact(const std::string& run_id, const std::string& kind) {
  ReadAccess read = read_access();
  Database& db = read.db;
  static const std::string sql =
      "SELECT " + std::string(kArtifactColumns) + " FROM artifacts WHERE run_id = ? AND kind = ?";
  auto q = db.query(sql, run_id, kind);
  if (!q->step()) return std::nullopt;
  return read_artifact(*q);
}

std::vector<Artifact> Store::list_artifacts(const std::string& run_id) {
  ReadAccess read = read_access();
  Database& db = read.db;
  Transaction tx(db, TxMode::Deferred);
  if (!run_exists(db, run_id)) throw NotFound("no run with id \"" + run_id + "\"");
  std::vector<Artifact> out;
  {
    static const std::string sql = "SELECT " + std::string(kArtifactColumns) +
                                   " FROM artifacts WHERE run_id = ? ORDER BY kind";
    auto q = db.query(sql, run_id);
    while (q->step())
      out.push_back(read_artifact(*q));
  }
  tx.commit();
  return out;
}

}  // namespace granular::db
