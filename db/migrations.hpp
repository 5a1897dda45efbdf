// The store's schema, as a list of numbered migrations (docs/store.md). The version a file is
// at lives in PRAGMA user_version; PRAGMA application_id marks the file as a granular store.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>

#include "db/database.hpp"

namespace granular::db {

// "GRNS": written by the first migration, checked at every open of a migrated file.
inline constexpr std::int32_t kApplicationId = 0x47524E53;

struct Migration {
  int version;                   // 1, 2, 3... in order, no gaps
  std::string_view description;  // one line, for the log
  std::string_view sql;          // a script without parameters
};

// Every migration of this build, oldest first.
std::span<const Migration> migrations();

// The newest schema version this build knows: migrations().back().version.
int latest_schema_version();

// The file's schema version (PRAGMA user_version; 0 for a new file).
int schema_version(Database& db);

// Brings the file up to the last of `list`, each migration in its own BEGIN IMMEDIATE
// transaction that also sets user_version, so a failing one leaves the file at the version
// before it and a concurrent opener never applies one twice. Returns how many were applied.
// Throws SchemaMismatch when the file is newer than `list` knows or belongs to another
// application, std::invalid_argument when `list` is not numbered 1, 2, 3..., and db::Error
// (naming the migration) when one fails.
int migrate(Database& db, std::span<const Migration> list);
inline int migrate(Database& db) {
  return migrate(db, migrations());
}

}  // namespace granular::db
