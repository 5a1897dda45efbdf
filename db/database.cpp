#include "db/database.hpp"

#include <spdlog/spdlog.h>
#include <sqlite3.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <thread>

#include "db/errors.hpp"

namespace granular::db {

namespace {

[[noreturn]] void throw_sqlite(sqlite3* db, int rc, std::string_view what) {
  const int code = db != nullptr ? sqlite3_extended_errcode(db) : rc;
  std::string message(what);
  message += ": ";
  message += db != nullptr ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  message += " (SQLite code " + std::to_string(code) + ")";
  if ((rc & 0xff) == SQLITE_BUSY || (rc & 0xff) == SQLITE_LOCKED) throw Busy(message, code);
  throw Error(message, code);
}

std::string shorten(std::string_view sql) {
  constexpr std::size_t kMax = 120;
  std::string s(sql.substr(0, kMax));
  for (char& c : s) {
    if (c == '\n') c = ' ';
  }
  if (sql.size() > kMax) s += "...";
  return s;
}

}  // namespace

Statement::Statement(sqlite3* db, std::string_view sql) : db_(db), sql_(sql) {
  // PERSISTENT: these statements live as long as the connection, which SQLite can plan for.
  const int rc = sqlite3_prepare_v3(db_, sql_.data(), static_cast<int>(sql_.size()),
                                    SQLITE_PREPARE_PERSISTENT, &stmt_, nullptr);
  if (rc != SQLITE_OK) {
    sqlite3_finalize(stmt_);
    throw_sqlite(db_, rc, "cannot prepare \"" + shorten(sql_) + "\"");
  }
}

Statement::~Statement() {
  sqlite3_finalize(stmt_);
}

void Statement::bind_int64(int index, std::int64_t value) {
  const int rc = sqlite3_bind_int64(stmt_, index, value);
  if (rc != SQLITE_OK) throw_sqlite(db_, rc, "cannot bind parameter " + std::to_string(index));
}

void Statement::bind_double(int index, double value) {
  const int rc = sqlite3_bind_double(stmt_, index, value);
  if (rc != SQLITE_OK) throw_sqlite(db_, rc, "cannot bind parameter " + std::to_string(index));
}

void Statement::bind_text(int index, std::string_view value) {
  const int rc =
      sqlite3_bind_text64(stmt_, index, value.data(), value.size(), SQLITE_TRANSIENT, SQLITE_UTF8);
  if (rc != SQLITE_OK) throw_sqlite(db_, rc, "cannot bind parameter " + std::to_string(index));
}

void Statement::bind_null(int index) {
  const int rc = sqlite3_bind_null(stmt_, index);
  if (rc != SQLITE_OK) throw_sqlite(db_, rc, "cannot bind parameter " + std::to_string(index));
}

int Statement::parameter_index(const char* name) const {
  const int index = sqlite3_bind_parameter_index(stmt_, name);
  if (index == 0) {
    throw std::logic_error(std::string("no parameter ") + name + " in \"" + shorten(sql_) + "\"");
  }
  return index;
}

bool Statement::step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  throw_sqlite(db_, rc, "\"" + shorten(sql_) + "\" failed");
}

void Statement::run() {
  while (step()) {
  }
}

void Statement::reset() {
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
}

bool Statement::is_null(int column) const {
  return sqlite3_column_type(stmt_, column) == SQLITE_NULL;
}

std::int64_t Statement::int64(int column) const {
  return sqlite3_column_int64(stmt_, column);
}

double Statement::real(int column) const {
  if (is_null(column)) return std::numeric_limits<double>::quiet_NaN();
  return sqlite3_column_double(stmt_, column);
}

std::string Statement::text(int column) const {
  const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, column));
  if (p == nullptr) return {};
  return std::string(p, static_cast<std::size_t>(sqlite3_column_bytes(stmt_, column)));
}

std::optional<std::int64_t> Statement::optional_int64(int column) const {
  if (is_null(column)) return std::nullopt;
  return int64(column);
}

std::optional<std::string> Statement::optional_text(int column) const {
  if (is_null(column)) return std::nullopt;
  return text(column);
}

Query::Query(Statement& statement) : s_(&statement) {
  if (s_->in_use_) {
    throw std::logic_error("statement already in use (nested query): \"" + shorten(s_->sql()) +
                           "\"");
  }
  s_->in_use_ = true;
}

Query::~Query() {
  if (s_ != nullptr) {
    s_->reset();
    s_->in_use_ = false;
  }
}

Database::Database(const std::filesystem::path& path, const OpenOptions& options)
    : path_(path), busy_timeout_ms_(options.busy_timeout_ms) {
  if (options.busy_timeout_ms < 0) {
    throw std::invalid_argument("busy_timeout_ms must be >= 0, got " +
                                std::to_string(options.busy_timeout_ms));
  }
  // NOMUTEX: the owner serialises every use, so SQLite's own per-connection mutex is redundant.
  const int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX;
  const int rc = sqlite3_open_v2(path_.c_str(), &db_, flags, nullptr);
  if (rc != SQLITE_OK) {
    const std::string message = "cannot open database " + path_.string() + ": " +
                                (db_ != nullptr ? sqlite3_errmsg(db_) : sqlite3_errstr(rc));
    sqlite3_close(db_);
    db_ = nullptr;
    throw Error(message, rc);
  }
  sqlite3_extended_result_codes(db_, 1);
  sqlite3_busy_timeout(db_, options.busy_timeout_ms);
  try {
    // The first read of the file: a file that is not a database fails here, not later.
    // Switching a new file to WAL takes a lock that SQLite does not always wait for through the
    // busy handler: with 8 connections opening one new file at once, on busy cores, one was
    // refused at once with "database is locked". So a busy switch is retried, for as long as
    // the busy timeout allows (each try may also wait in the busy handler, so a refused open
    // can take up to about twice the busy timeout).
    std::string mode;
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::milliseconds(options.busy_timeout_ms);
    for (;;) {
      try {
        Statement s(db_, "PRAGMA journal_mode = WAL");
        if (s.step()) mode = s.text(0);
        break;
      } catch (const Error& e) {
        const int primary = e.code() & 0xff;
        if ((primary != SQLITE_BUSY && primary != SQLITE_LOCKED) ||
            std::chrono::steady_clock::now() >= deadline)
          throw;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    }
    if (mode != "wal" && path_ != ":memory:") {
      throw Error("database " + path_.string() + " refused WAL journaling (journal_mode is \"" +
                  mode + "\")");
    }
    // A page cache of 64 MiB (SQLite's default is 2 MiB): a study of 100 000 runs is one
    // transaction of about 60 MB, and a cache smaller than that spills pages to the WAL in the
    // middle of it (submitting took 17 s, mostly in those writes).
    exec("PRAGMA synchronous = NORMAL; PRAGMA foreign_keys = ON; PRAGMA cache_size = -65536;");
    if (pragma_int("PRAGMA foreign_keys") != 1) {
      throw Error("this SQLite build cannot enforce foreign keys (" + path_.string() + ")");
    }
  } catch (const Error& e) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw Error("cannot open database " + path_.string() + ": " + e.what(), e.code());
  }
}

Database::~Database() {
  cache_.clear();  // finalize every statement first, or close fails with SQLITE_BUSY
  if (db_ != nullptr) {
    const int rc = sqlite3_close(db_);
    if (rc != SQLITE_OK) spdlog::error("closing {}: {}", path_.string(), sqlite3_errstr(rc));
  }
}

Statement& Database::cached(std::string_view sql) {
  auto it = cache_.find(sql);
  if (it == cache_.end()) {
    it = cache_.emplace(std::string(sql), std::make_unique<Statement>(db_, sql)).first;
  }
  return *it->second;
}

void Database::exec(std::string_view sql) {
  const std::string script(sql);
  char* error = nullptr;
  const int rc = sqlite3_exec(db_, script.c_str(), nullptr, nullptr, &error);
  if (rc != SQLITE_OK) {
    const int code = sqlite3_extended_errcode(db_);
    // Appended piecewise: GCC 12 warns (-Wrestrict, falsely) on "literal" + std::string&&.
    std::string message = "\"";
    message += shorten(sql);
    message += "\" failed: ";
    message += error != nullptr ? error : sqlite3_errstr(rc);
    message += " (SQLite code " + std::to_string(code) + ")";
    sqlite3_free(error);
    if ((rc & 0xff) == SQLITE_BUSY) throw Busy(message, code);
    throw Error(message, code);
  }
}

std::int64_t Database::pragma_int(std::string_view sql) {
  Statement s(db_, sql);
  if (!s.step()) throw Error("\"" + shorten(sql) + "\" returned no row");
  return s.int64(0);
}

std::int64_t Database::changes() const {
  return sqlite3_changes64(db_);
}

bool Database::in_transaction() const {
  return sqlite3_get_autocommit(db_) == 0;
}

Transaction::Transaction(Database& db, TxMode mode) : db_(db) {
  if (mode == TxMode::Deferred) {
    db_.exec("BEGIN DEFERRED");
    open_ = true;
    return;
  }
  // The busy handler already waits busy_timeout for the write lock; a few more rounds cover a
  // burst of writers longer than that, with a short pause so the holder can finish.
  constexpr int kAttempts = 4;
  for (int attempt = 1;; ++attempt) {
    try {
      db_.exec("BEGIN IMMEDIATE");
      open_ = true;
      return;
    } catch (const Busy& e) {
      if (attempt == kAttempts) {
        throw Busy("database " + db_.path().string() + " stayed locked by another writer for " +
                       std::to_string(kAttempts) + " x " + std::to_string(db_.busy_timeout_ms()) +
                       " ms: " + e.what(),
                   e.code());
      }
      spdlog::warn("{}: write lock busy, retrying ({}/{})", db_.path().string(), attempt,
                   kAttempts);
      std::this_thread::sleep_for(std::chrono::milliseconds(10 * attempt));
    }
  }
}

Transaction::~Transaction() {
  if (!open_) return;
  try {
    db_.exec("ROLLBACK");
  } catch (const std::exception& e) {
    // SQLite may have rolled back already (after SQLITE_FULL, SQLITE_IOERR...); nothing is left
    // to undo then, and a destructor must not throw.
    spdlog::debug("rollback on {}: {}", db_.path().string(), e.what());
  }
}

void Transaction::commit() {
  db_.exec("COMMIT");
  open_ = false;
}

}  // namespace granular::db
