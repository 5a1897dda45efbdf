// Studies: submission (idempotency and reuse of identical runs), reading, listing, cancelling;
// and reading runs.
#include <spdlog/spdlog.h>

#include <array>
#include <cmath>
#include <stdexcept>

#include "db/errors.hpp"
#include "db/store.hpp"
#include "db/store_internal.hpp"

namespace granular::db {

namespace {

constexpr std::array<std::string_view, 2> kListKeys = {"state", "name"};

void validate(const NewStudy& study) {
  detail::require_nonempty("study_json", study.study_json);
  if (study.runs.empty()) throw std::invalid_argument("a study needs at least one run, got none");
  if (study.max_attempts < 1) {
    throw std::invalid_argument("max_attempts must be >= 1, got " +
                                std::to_string(study.max_attempts));
  }
  for (std::size_t i = 0; i < study.runs.size(); ++i) {
    const NewRun& r = study.runs[i];
    const std::string at = "runs[" + std::to_string(i) + "]";
    detail::require_nonempty(at + ".name", r.name);
    detail::require_nonempty(at + ".params_text", r.params_text);
    if (!std::isfinite(r.size_span)) {
      throw std::invalid_argument(at + ".size_span must be finite, got " +
                                  std::to_string(r.size_span));
    }
    bool hex = r.params_hash.size() == 64;
    for (char c : r.params_hash)
      hex = hex && ((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'));
    if (!hex) {
      throw std::invalid_argument(at + ".params_hash must be 64 lowercase hex digits, got \"" +
                                  r.params_hash + "\"");
    }
  }
}

std::string study_sql(const detail::Filter& f, bool after) {
  std::string sql = "SELECT " + std::string(detail::kStudyColumns) + " FROM studies s WHERE 1";
  if (f.state) sql += " AND s.state = :state";
  if (f.name) sql += " AND s.name = :name";
  if (after) sql += " AND (s.created_at, s.id) < (:created, :id)";
  return sql + " ORDER BY s.created_at DESC, s.id DESC LIMIT :limit";
}

std::string run_sql(const detail::Filter& f, bool after) {
  std::string sql =
      "SELECT " + std::string(detail::kRunColumns) + " FROM runs r WHERE r.study_id = :study";
  if (f.state) sql += " AND r.state = :state";
  if (f.name) sql += " AND r.name = :name";
  if (after) sql += " AND r.ordinal > :after";
  return sql + " ORDER BY r.ordinal LIMIT :limit";
}

}  // namespace

SubmitOutcome Store::submit_study(const NewStudy& study, std::int64_t now_ms) {
  validate(study);
  const WriteLock lock(*this);
  Transaction tx(db_, TxMode::Immediate);
  SubmitOutcome out;

  if (!study.request_id.empty()) {
    std::optional<std::string> known;
    {
      auto q = db_.query(
          "SELECT s.id, t.study_json FROM studies s JOIN study_texts t "
          "ON t.study_id = s.id WHERE s.request_id = ?",
          study.request_id);
      if (q->step()) {
        known = q->text(0);
        if (q->text(1) != study.study_json) {
          throw Conflict("request_id \"" + study.request_id + "\" was already used for study " +
                         *known + " with another study");
        }
      }
    }
    if (known) {
      out.study_id = *known;
      out.existed = true;
      auto q = db_.query("SELECT id FROM runs WHERE study_id = ? ORDER BY ordinal", *known);
      while (q->step())
        out.run_ids.push_back(q->text(0));
      return out;  // nothing written: the rollback of tx is a no-op
    }
  }

  out.study_id = new_id("st");
  db_.query("INSERT INTO studies (id, request_id, name, created_at) VALUES (?, ?, ?, ?)",
            out.study_id,
            study.request_id.empty() ? std::nullopt : std::optional<std::string>(study.request_id),
            study.name, now_ms)
      ->run();
  db_.query("INSERT INTO study_texts (study_id, study_json) VALUES (?, ?)", out.study_id,
            study.study_json)
      ->run();

  for (std::size_t i = 0; i < study.runs.size(); ++i) {
    const NewRun& run = study.runs[i];
    const std::string run_id = new_id("run");
    const char* state = "QUEUED";
    std::optional<std::string> source;
    std::optional<std::int64_t> finished_at;
    std::optional<double> progress;
    {
      // The computing run, never a copy of it, so that every copy points at the real one.
      auto q = db_.query(
          "SELECT coalesce(reused_from, id), progress_strain FROM runs "
          "WHERE params_hash = ? AND state = 'SUCCEEDED' ORDER BY finished_at, rowid LIMIT 1",
          run.params_hash);
      if (q->step()) {
        source = q->text(0);
        if (!q->is_null(1)) progress = q->real(1);
        state = "SUCCEEDED";
        finished_at = now_ms;
      }
    }
    if (!source) {
      auto q = db_.query(
          "SELECT id FROM runs WHERE params_hash = ? AND state IN ('QUEUED', 'RUNNING') "
          "AND reused_from IS NULL ORDER BY rowid LIMIT 1",
          run.params_hash);
      if (q->step()) source = q->text(0);
    }
    db_.query(
           "INSERT INTO runs (id, study_id, ordinal, size_span, seed, name, params_hash, "
           "params_text, state, max_attempts, reused_from, progress_strain, created_at, "
           "finished_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
           run_id, out.study_id, static_cast<std::int64_t>(i), run.size_span,
           detail::seed_to_sql(run.seed), run.name, run.params_hash, run.params_text, state,
           study.max_attempts, source, progress, now_ms, finished_at)
        ->run();
    if (finished_at) {
      copy_result_locked(*source, run_id, now_ms);
      ++out.reused;
    } else if (source) {
      ++out.waiting;
    }
    out.run_ids.push_back(run_id);
  }
  tx.commit();
  spdlog::info("study {} submitted: {} runs ({} reused, {} waiting on identical runs)",
               out.study_id, out.run_ids.size(), out.reused, out.waiting);
  return out;
}

std::optional<StudyRecord> Store::get_study(const std::string& study_id) {
  ReadAccess read = read_access();
  Database& db = read.db;
  static const std::string sql = "SELECT " + std::string(detail::kStudyColumns) +
                                 ", t.study_json FROM studies s JOIN study_texts t "
                                 "ON t.study_id = s.id WHERE s.id = ?";
  auto q = db.query(sql, study_id);
  if (!q->step()) return std::nullopt;
  StudyRecord r{detail::read_study_summary(*q), q->text(11)};
  return r;
}

Page<StudySummary> Store::list_studies(const ListQuery& query) {
  const detail::Filter f = detail::parse_filter(query.filter, kListKeys);
  const int size = detail::page_size(query);
  std::optional<detail::PageKey> after;
  if (!query.page_token.empty()) {
    after = detail::decode_page_token(query.page_token, "studies", "", query.filter);
  }
  ReadAccess read = read_access();
  Database& db = read.db;
  auto q = db.query(study_sql(f, after.has_value()));
  if (f.state) q->bind(":state", to_string(*f.state));
  if (f.name) q->bind(":name", *f.name);
  if (after) {
    q->bind(":created", after->number);
    q->bind(":id", after->id);
  }
  // One more than the page: whether a next page exists, without a count.
  q->bind(":limit", size + 1);
  Page<StudySummary> page;
  while (q->step()) {
    if (static_cast<int>(page.items.size()) == size) {
      const StudySummary& last = page.items.back();
      page.next_page_token =
          detail::encode_page_token("studies", "", query.filter, {last.created_at, last.id});
      break;
    }
    page.items.push_back(detail::read_study_summary(*q));
  }
  return page;
}

int Store::cancel_study(const std::string& study_id, std::int64_t now_ms) {
  const WriteLock lock(*this);
  Transaction tx(db_, TxMode::Immediate);
  db_.query("UPDATE studies SET cancel_requested = 1 WHERE id = ?", study_id)->run();
  if (db_.changes() == 0) throw NotFound("no study with id \"" + study_id + "\"");
  db_.query(
         "UPDATE runs SET state = 'CANCELLED', finished_at = ? WHERE study_id = ? AND state = "
         "'QUEUED'",
         now_ms, study_id)
      ->run();
  const auto cancelled = static_cast<int>(db_.changes());
  std::int64_t running = 0;
  {
    auto q = db_.query("SELECT n_running FROM studies WHERE id = ?", study_id);
    if (q->step()) running = q->int64(0);
  }
  tx.commit();
  spdlog::info(
      "study {} cancelled: {} queued runs cancelled, {} running told at their next "
      "heartbeat",
      study_id, cancelled, running);
  return cancelled;
}

std::optional<RunRecord> Store::get_run(const std::string& run_id) {
  ReadAccess read = read_access();
  Database& db = read.db;
  static const std::string sql =
      "SELECT " + std::string(detail::kRunColumns) + " FROM runs r WHERE r.id = ?";
  auto q = db.query(sql, run_id);
  if (!q->step()) return std::nullopt;
  return detail::read_run(*q);
}

Page<RunRecord> Store::list_runs(const std::string& study_id, const ListQuery& query) {
  const detail::Filter f = detail::parse_filter(query.filter, kListKeys);
  const int size = detail::page_size(query);
  std::optional<detail::PageKey> after;
  if (!query.page_token.empty()) {
    after = detail::decode_page_token(query.page_token, "runs", study_id, query.filter);
  }
  ReadAccess read = read_access();
  Database& db = read.db;
  Transaction tx(db, TxMode::Deferred);
  {
    auto q = db.query("SELECT 1 FROM studies WHERE id = ?", study_id);
    if (!q->step()) throw NotFound("no study with id \"" + study_id + "\"");
  }
  Page<RunRecord> page;
  {
    auto q = db.query(run_sql(f, after.has_value()));
    q->bind(":study", study_id);
    if (f.state) q->bind(":state", to_string(*f.state));
    if (f.name) q->bind(":name", *f.name);
    if (after) q->bind(":after", after->number);
    q->bind(":limit", size + 1);
    while (q->step()) {
      if (static_cast<int>(page.items.size()) == size) {
        page.next_page_token = detail::encode_page_token("runs", study_id, query.filter,
                                                         {page.items.back().ordinal, ""});
        break;
      }
      page.items.push_back(detail::read_run(*q));
    }
  }
  tx.commit();
  return page;
}

std::optional<RunRecord> Store::find_run_by_name(const std::string& study_id,
                                                 const std::string& name) {
  ReadAccess read = read_access();
  Database& db = read.db;
  static const std::string sql =
      "SELECT " + std::string(detail::kRunColumns) +
      " FROM runs r WHERE r.study_id = ? AND r.name = ? ORDER BY r.ordinal LIMIT 1";
  auto q = db.query(sql, study_id, name);
  if (!q->step()) return std::nullopt;
  return detail::read_run(*q);
}

}  // namespace granular::db
