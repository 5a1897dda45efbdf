#include "db/migrations.hpp"

#include <spdlog/spdlog.h>

#include <array>
#include <stdexcept>
#include <string>

#include "db/errors.hpp"

namespace granular::db {

namespace {

// Version 1. STRICT tables, so a value of the wrong type is an error instead of being stored
// as whatever SQLite makes of it. Times are unix milliseconds. Measured values are nullable:
// SQLite stores a bound NaN as NULL, and the store reads NULL back as NaN.
constexpr std::string_view kSchema1 = R"sql(
CREATE TABLE studies (
  id               TEXT PRIMARY KEY,
  request_id       TEXT UNIQUE,
  name             TEXT NOT NULL,
  study_json       TEXT NOT NULL,
  created_at       INTEGER NOT NULL,
  cancel_requested INTEGER NOT NULL DEFAULT 0 CHECK (cancel_requested IN (0, 1)),
  -- Runs per state, kept by the runs_count_* triggers, so that listing or reading a study
  -- never scans its runs.
  n_queued         INTEGER NOT NULL DEFAULT 0,
  n_running        INTEGER NOT NULL DEFAULT 0,
  n_succeeded      INTEGER NOT NULL DEFAULT 0,
  n_failed         INTEGER NOT NULL DEFAULT 0,
  n_cancelled      INTEGER NOT NULL DEFAULT 0,
  -- The study's state, derived from the counts (docs/store.md); a column so it can be indexed.
  state            TEXT NOT NULL GENERATED ALWAYS AS (CASE
    WHEN n_succeeded = n_queued + n_running + n_succeeded + n_failed + n_cancelled
      THEN 'SUCCEEDED'
    WHEN n_running > 0 THEN 'RUNNING'
    WHEN cancel_requested = 1 THEN 'CANCELLED'
    WHEN n_queued = 0 THEN CASE WHEN n_failed > 0 THEN 'FAILED' ELSE 'CANCELLED' END
    WHEN n_queued = n_queued + n_running + n_succeeded + n_failed + n_cancelled THEN 'QUEUED'
    ELSE 'RUNNING' END) VIRTUAL
) STRICT;

CREATE INDEX studies_by_created ON studies (created_at, id);
CREATE INDEX studies_by_state ON studies (state, created_at, id);

CREATE TABLE runs (
  id                TEXT PRIMARY KEY,
  study_id          TEXT NOT NULL REFERENCES studies (id) ON DELETE CASCADE,
  ordinal           INTEGER NOT NULL CHECK (ordinal >= 0),
  size_span         REAL NOT NULL,
  seed              INTEGER NOT NULL,  -- the uint64 seed's bits, as a signed integer
  name              TEXT NOT NULL,
  params_hash       TEXT NOT NULL,
  params_text       TEXT NOT NULL,
  state             TEXT NOT NULL
                    CHECK (state IN ('QUEUED', 'RUNNING', 'SUCCEEDED', 'FAILED', 'CANCELLED')),
  attempts          INTEGER NOT NULL DEFAULT 0,
  max_attempts      INTEGER NOT NULL CHECK (max_attempts >= 1),
  lease_owner       TEXT,
  lease_expires_at  INTEGER,
  last_heartbeat_at INTEGER,
  progress_strain   REAL,
  last_error        TEXT,
  -- SUCCEEDED: the run whose result this one copied. QUEUED: the in-flight run this one
  -- waits for (it is not claimable then). NULL: computed here.
  reused_from       TEXT REFERENCES runs (id),
  created_at        INTEGER NOT NULL,
  started_at        INTEGER,
  finished_at       INTEGER,
  UNIQUE (study_id, ordinal),
  CHECK (attempts BETWEEN 0 AND max_attempts),
  CHECK ((state = 'RUNNING') = (lease_owner IS NOT NULL AND lease_expires_at IS NOT NULL))
) STRICT;

-- The claim query: oldest first among the runs a worker may take. rowid breaks ties of
-- created_at in insertion (ordinal) order.
CREATE INDEX runs_claimable ON runs (created_at) WHERE state = 'QUEUED' AND reused_from IS NULL;
CREATE INDEX runs_by_lease ON runs (lease_expires_at) WHERE state = 'RUNNING';
CREATE INDEX runs_by_hash ON runs (params_hash, state);
CREATE INDEX runs_by_source ON runs (reused_from) WHERE reused_from IS NOT NULL;

CREATE TRIGGER runs_count_insert AFTER INSERT ON runs BEGIN
  UPDATE studies SET
    n_queued    = n_queued    + (NEW.state = 'QUEUED'),
    n_running   = n_running   + (NEW.state = 'RUNNING'),
    n_succeeded = n_succeeded + (NEW.state = 'SUCCEEDED'),
    n_failed    = n_failed    + (NEW.state = 'FAILED'),
    n_cancelled = n_cancelled + (NEW.state = 'CANCELLED')
  WHERE id = NEW.study_id;
END;

CREATE TRIGGER runs_count_update AFTER UPDATE OF state ON runs WHEN OLD.state <> NEW.state
BEGIN
  UPDATE studies SET
    n_queued    = n_queued    + (NEW.state = 'QUEUED')    - (OLD.state = 'QUEUED'),
    n_running   = n_running   + (NEW.state = 'RUNNING')   - (OLD.state = 'RUNNING'),
    n_succeeded = n_succeeded + (NEW.state = 'SUCCEEDED') - (OLD.state = 'SUCCEEDED'),
    n_failed    = n_failed    + (NEW.state = 'FAILED')    - (OLD.state = 'FAILED'),
    n_cancelled = n_cancelled + (NEW.state = 'CANCELLED') - (OLD.state = 'CANCELLED')
  WHERE id = NEW.study_id;
END;

CREATE TRIGGER runs_count_delete AFTER DELETE ON runs BEGIN
  UPDATE studies SET
    n_queued    = n_queued    - (OLD.state = 'QUEUED'),
    n_running   = n_running   - (OLD.state = 'RUNNING'),
    n_succeeded = n_succeeded - (OLD.state = 'SUCCEEDED'),
    n_failed    = n_failed    - (OLD.state = 'FAILED'),
    n_cancelled = n_cancelled - (OLD.state = 'CANCELLED')
  WHERE id = OLD.study_id;
END;

-- A run that ends without a result frees the runs waiting for it: they become ordinary queued
-- runs and compute the result themselves. Here rather than in C++ so that no path to FAILED or
-- CANCELLED can forget it.
CREATE TRIGGER runs_release_waiters AFTER UPDATE OF state ON runs
WHEN NEW.state IN ('FAILED', 'CANCELLED')
BEGIN
  UPDATE runs SET reused_from = NULL WHERE reused_from = NEW.id AND state = 'QUEUED';
END;

CREATE TABLE metrics (
  run_id            TEXT NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
  step              INTEGER NOT NULL,
  strain            REAL,
  time              REAL,
  solid_fraction    REAL,
  sxx               REAL,
  syy               REAL,
  sxy               REAL,
  p                 REAL,
  q                 REAL,
  q_over_p          REAL,
  coordination      REAL,
  floating_fraction REAL,
  wall_normal       REAL,
  wall_shear        REAL,
  nlgs_iterations   INTEGER,
  nlgs_residual     REAL,
  max_penetration   REAL,
  kinetic_energy    REAL,
  PRIMARY KEY (run_id, step)
) STRICT, WITHOUT ROWID;

CREATE TABLE results (
  run_id                 TEXT PRIMARY KEY REFERENCES runs (id) ON DELETE CASCADE,
  solid_fraction_mean    REAL,
  solid_fraction_std     REAL,
  q_over_p_mean          REAL,
  q_over_p_std           REAL,
  p_mean                 REAL,
  p_std                  REAL,
  coordination_mean      REAL,
  coordination_std       REAL,
  floating_fraction_mean REAL,
  floating_fraction_std  REAL,
  from_strain            REAL,
  steady_rows            INTEGER NOT NULL,
  result_json            TEXT NOT NULL,
  created_at             INTEGER NOT NULL
) STRICT;

CREATE TABLE artifacts (
  run_id     TEXT NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
  kind       TEXT NOT NULL CHECK (kind <> ''),
  path       TEXT NOT NULL,
  size       INTEGER NOT NULL CHECK (size >= 0),
  sha256     TEXT NOT NULL,
  created_at INTEGER NOT NULL,
  PRIMARY KEY (run_id, kind)
) STRICT, WITHOUT ROWID;

CREATE TABLE workers (
  id            TEXT PRIMARY KEY,
  host          TEXT NOT NULL,
  slots         INTEGER NOT NULL CHECK (slots >= 1),
  registered_at INTEGER NOT NULL,
  last_seen     INTEGER NOT NULL
) STRICT;
)sql";

// Version 2: the run's own checks of its solve in every time-series row (SeriesRow). Rows
// stored before have NULL there, read back as NaN.
constexpr std::string_view kSchema2 = R"sql(
ALTER TABLE metrics ADD COLUMN balance_yy REAL;
ALTER TABLE metrics ADD COLUMN balance_xy REAL;
ALTER TABLE metrics ADD COLUMN unbalanced_mean REAL;
ALTER TABLE metrics ADD COLUMN unbalanced_max REAL;
ALTER TABLE metrics ADD COLUMN capped_fraction REAL;
)sql";

// Version 3: a study's JSON text in a table of its own. Every run inserted or changed updates
// its study's counters (the triggers of version 1), and SQLite rewrites the whole row on an
// update: with the text in the row, submitting 100 000 runs of a 700 KB study rewrote it 100 000
// times (70 GB of copying, minutes with the store locked).
constexpr std::string_view kSchema3 = R"sql(
CREATE TABLE study_texts (
  study_id   TEXT PRIMARY KEY REFERENCES studies (id) ON DELETE CASCADE,
  study_json TEXT NOT NULL
) STRICT;
INSERT INTO study_texts (study_id, study_json) SELECT id, study_json FROM studies;
ALTER TABLE studies DROP COLUMN study_json;
)sql";

constexpr std::array kMigrations = {
    Migration{1, "studies, runs, metrics, results, artifacts, workers", kSchema1},
    Migration{2, "solver checks in the metrics", kSchema2},
    Migration{3, "study texts apart from the study rows", kSchema3},
};

}  // namespace

std::span<const Migration> migrations() {
  return kMigrations;
}

int latest_schema_version() {
  return kMigrations.back().version;
}

int schema_version(Database& db) {
  return static_cast<int>(db.pragma_int("PRAGMA user_version"));
}

int migrate(Database& db, std::span<const Migration> list) {
  for (std::size_t i = 0; i < list.size(); ++i) {
    if (list[i].version != static_cast<int>(i) + 1) {
      throw std::invalid_argument("migration " + std::to_string(i) + " has version " +
                                  std::to_string(list[i].version) + ", expected " +
                                  std::to_string(i + 1) + " (versions are 1, 2, 3...)");
    }
  }
  const int known = list.empty() ? 0 : list.back().version;
  const auto check = [&](int version) {
    if (version > known) {
      throw SchemaMismatch("database " + db.path().string() + " has schema version " +
                           std::to_string(version) + ", newer than version " +
                           std::to_string(known) +
                           ", the newest this build knows: use a newer granular build");
    }
    // A fresh file has application_id 0; any other value is somebody else's file.
    const auto id = db.pragma_int("PRAGMA application_id");
    if (id != kApplicationId && (version > 0 || id != 0)) {
      throw SchemaMismatch("database " + db.path().string() + " is not a granular store " +
                           "(application_id " + std::to_string(id) + ", user_version " +
                           std::to_string(version) + ")");
    }
  };
  // Checked before taking the write lock, so a too-new file is refused without blocking.
  check(schema_version(db));

  int applied = 0;
  for (const Migration& m : list) {
    Transaction tx(db, TxMode::Immediate);
    // Read again under the lock: another process may have migrated in between.
    const int current = schema_version(db);
    check(current);
    if (current >= m.version) continue;
    try {
      if (current == 0) db.exec("PRAGMA application_id = " + std::to_string(kApplicationId));
      db.exec(m.sql);
    } catch (const Error& e) {
      throw Error("migration " + std::to_string(m.version) + " (" + std::string(m.description) +
                      ") of " + db.path().string() + " failed: " + e.what(),
                  e.code());
    }
    // PRAGMA takes no bound parameters; the value is our own integer.
    db.exec("PRAGMA user_version = " + std::to_string(m.version));
    tx.commit();
    ++applied;
    spdlog::info("{}: schema migrated to version {} ({})", db.path().string(), m.version,
                 m.description);
  }
  return applied;
}

}  // namespace granular::db
