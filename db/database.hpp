// A thin RAII layer over the SQLite C API: one connection, prepared statements cached by their
// SQL text, and transactions that roll back unless committed. Not thread-safe: one thread at a
// time per Database (Store puts a mutex in front of it).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <unordered_map>

struct sqlite3;
struct sqlite3_stmt;

namespace granular::db {

struct OpenOptions {
  // How long a statement waits for another connection's write lock before SQLITE_BUSY.
  int busy_timeout_ms = 5000;
};

namespace detail {
template <class T>
struct is_optional : std::false_type {};
template <class T>
struct is_optional<std::optional<T>> : std::true_type {};
}  // namespace detail

// One prepared statement. Parameters are 1-based, columns 0-based, as in SQLite.
class Statement {
 public:
  Statement(sqlite3* db, std::string_view sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  void bind_int64(int index, std::int64_t value);
  void bind_double(int index, double value);  // NaN is stored as NULL (SQLite has no NaN)
  void bind_text(int index, std::string_view value);
  void bind_null(int index);
  // The index of a named parameter (":name"); throws when the SQL has none of that name.
  int parameter_index(const char* name) const;

  // Binds any supported value: integers (not uint64, whose top half SQLite cannot hold), bool,
  // doubles, strings, std::nullopt and std::optional of those.
  template <class T>
  void bind(int index, const T& value) {
    using V = std::decay_t<T>;
    if constexpr (std::is_same_v<V, std::nullopt_t>) {
      bind_null(index);
    } else if constexpr (detail::is_optional<V>::value) {
      if (value) {
        bind(index, *value);
      } else {
        bind_null(index);
      }
    } else if constexpr (std::is_same_v<V, bool>) {
      bind_int64(index, value ? 1 : 0);
    } else if constexpr (std::is_integral_v<V>) {
      static_assert(!(std::is_unsigned_v<V> && sizeof(V) >= sizeof(std::int64_t)),
                    "bind a uint64 as int64 explicitly: SQLite integers are signed");
      bind_int64(index, static_cast<std::int64_t>(value));
    } else if constexpr (std::is_floating_point_v<V>) {
      bind_double(index, static_cast<double>(value));
    } else {
      bind_text(index, std::string_view(value));
    }
  }
  template <class T>
  void bind(const char* name, const T& value) {
    bind(parameter_index(name), value);
  }
  template <class... A>
  void bind_all(const A&... args) {
    int index = 0;
    (bind(++index, args), ...);
  }

  // Steps once: true when a row is ready, false when done. Throws db::Error on failure.
  bool step();
  // Steps a statement that returns no row (or whose rows do not matter) to completion.
  void run();
  // Rewinds and clears bindings so that no read lock lingers between uses.
  void reset();

  bool is_null(int column) const;
  std::int64_t int64(int column) const;
  double real(int column) const;  // NULL reads as NaN (the value that was bound)
  std::string text(int column) const;
  std::optional<std::int64_t> optional_int64(int column) const;
  std::optional<std::string> optional_text(int column) const;

  const std::string& sql() const { return sql_; }

 private:
  friend class Query;
  bool in_use_ = false;  // held by a Query: a cached statement must not be re-entered
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  std::string sql_;
};

// One use of a cached statement: resets it when it goes out of scope.
class Query {
 public:
  explicit Query(Statement& statement);
  ~Query();
  Query(const Query&) = delete;
  Query& operator=(const Query&) = delete;
  Query(Query&& other) noexcept : s_(other.s_) { other.s_ = nullptr; }
  Query& operator=(Query&&) = delete;

  Statement* operator->() const { return s_; }
  Statement& operator*() const { return *s_; }

 private:
  Statement* s_;
};

class Database {
 public:
  // Opens (creating when missing) the file with WAL journaling, synchronous=NORMAL (durable
  // across process crashes, and a power loss loses at most the last commits, never the file's
  // consistency), foreign keys on, and the busy timeout. Throws db::Error naming the path.
  explicit Database(const std::filesystem::path& path, const OpenOptions& options = {});
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  // The cached statement of `sql`, prepared on first use, with `args` bound in order.
  template <class... A>
  Query query(std::string_view sql, const A&... args) {
    Query q(cached(sql));
    q->bind_all(args...);
    return q;
  }
  Statement& cached(std::string_view sql);

  // Runs a script of statements without parameters (schema, pragmas, BEGIN/COMMIT).
  void exec(std::string_view sql);
  // Runs a one-row query without parameters and returns its first column as an integer.
  std::int64_t pragma_int(std::string_view sql);

  std::int64_t changes() const;
  bool in_transaction() const;
  const std::filesystem::path& path() const { return path_; }
  sqlite3* handle() const { return db_; }
  int busy_timeout_ms() const { return busy_timeout_ms_; }

 private:
  struct Hash {
    using is_transparent = void;
    std::size_t operator()(std::string_view s) const { return std::hash<std::string_view>{}(s); }
  };
  std::filesystem::path path_;
  sqlite3* db_ = nullptr;
  int busy_timeout_ms_ = 0;
  std::unordered_map<std::string, std::unique_ptr<Statement>, Hash, std::equal_to<>> cache_;
};

enum class TxMode {
  Deferred,   // reads: a consistent snapshot, no lock taken on other connections' writes
  Immediate,  // writes: takes the write lock at BEGIN, so no upgrade can deadlock later
};

// A transaction that rolls back unless commit() is called. BEGIN IMMEDIATE is retried on
// SQLITE_BUSY (beyond the busy timeout) a few times before db::Busy is thrown.
class Transaction {
 public:
  Transaction(Database& db, TxMode mode);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit();

 private:
  Database& db_;
  bool open_ = false;
};

}  // namespace granular::db
