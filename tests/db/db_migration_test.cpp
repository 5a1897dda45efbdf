// The store's connection settings and schema migrations (db/database.hpp, db/migrations.hpp).
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "db/database.hpp"
#include "db/errors.hpp"
#include "db/migrations.hpp"
#include "db/store.hpp"

namespace granular::db {
namespace {

namespace fs = std::filesystem;

class MigrationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device rd;
    dir_ = fs::temp_directory_path() /
           ("granular-db-migration-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path file(const std::string& name = "store.db") const { return dir_ / name; }

  fs::path dir_;
};

std::vector<std::string> tables(Database& db) {
  std::vector<std::string> out;
  auto q = db.query("SELECT name FROM sqlite_schema WHERE type = 'table' ORDER BY name");
  while (q->step())
    out.push_back(q->text(0));
  return out;
}

TEST_F(MigrationTest, FreshFileGetsEveryTableAndTheConnectionSettings) {
  Database db(file());
  EXPECT_EQ(schema_version(db), 0);
  EXPECT_EQ(migrate(db), latest_schema_version());
  EXPECT_EQ(schema_version(db), latest_schema_version());
  EXPECT_EQ(db.pragma_int("PRAGMA application_id"), kApplicationId);
  const std::vector<std::string> expected = {"artifacts", "metrics",     "results", "runs",
                                             "studies",   "study_texts", "workers"};
  EXPECT_EQ(tables(db), expected);
  EXPECT_EQ(db.pragma_int("PRAGMA foreign_keys"), 1);
  EXPECT_EQ(db.pragma_int("PRAGMA synchronous"), 1);  // NORMAL
  auto q = db.query("PRAGMA journal_mode");
  ASSERT_TRUE(q->step());
  EXPECT_EQ(q->text(0), "wal");
}

TEST_F(MigrationTest, ReopeningAMigratedFileAppliesNothingAndKeepsTheData) {
  {
    Store store(file());
    NewStudy s;
    s.name = "kept";
    s.study_json = "{}";
    s.runs.push_back({0.5, 1, "A-S0.500-seed1", std::string(64, 'a'), "granular-run/1\n"});
    store.submit_study(s, 1000);
  }
  {
    Database db(file());
    EXPECT_EQ(migrate(db), 0);
    EXPECT_EQ(schema_version(db), latest_schema_version());
  }
  Store store(file());
  const auto page = store.list_studies({});
  ASSERT_EQ(page.items.size(), 1u);
  EXPECT_EQ(page.items[0].name, "kept");
}

// A store of version 1 (no solver-check columns in `metrics`, the study text in the study's
// row) opened by this build: migrated, its rows and texts kept, the new columns NaN in them.
TEST_F(MigrationTest, AVersionOneStoreKeepsItsRowsWithTheSolverChecksNan) {
  {
    Database db(file());
    db.exec(migrations()[0].sql);
    db.exec("PRAGMA application_id = " + std::to_string(kApplicationId) +
            "; PRAGMA user_version = 1");
    db.exec(
        "INSERT INTO studies (id, name, study_json, created_at) VALUES ('st-1', 'old', "
        "'{\"name\":\"old\"}', 1);"
        "INSERT INTO runs (id, study_id, ordinal, size_span, seed, name, params_hash, "
        "params_text, state, max_attempts, created_at) VALUES ('run-1', 'st-1', 0, 0.5, 1, "
        "'A-S0.500-seed1', 'h', 'granular-run/1', 'QUEUED', 3, 1);"
        "INSERT INTO metrics (run_id, step, strain, q_over_p, kinetic_energy) VALUES "
        "('run-1', 100, 0.01, 0.41, 2e-5)");
  }
  Store store(file());
  {
    Database db(file());
    EXPECT_EQ(schema_version(db), latest_schema_version());
  }
  const auto study = store.get_study("st-1");
  ASSERT_TRUE(study.has_value());
  EXPECT_EQ(study->study_json, "{\"name\":\"old\"}");
  EXPECT_EQ(study->summary.name, "old");
  const std::vector<MetricRow> rows = store.series("run-1", 0, 10);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].step, 100);
  EXPECT_DOUBLE_EQ(rows[0].q_over_p, 0.41);
  EXPECT_DOUBLE_EQ(rows[0].kinetic_energy, 2e-5);
  for (const double v : {rows[0].balance_yy, rows[0].balance_xy, rows[0].unbalanced_mean,
                         rows[0].unbalanced_max, rows[0].capped_fraction})
    EXPECT_TRUE(std::isnan(v));
}

TEST_F(MigrationTest, AFileOfANewerBuildIsRefusedNamingBothVersions) {
  { Store store(file()); }
  const int newer = latest_schema_version() + 1;
  {
    Database db(file());
    db.exec("PRAGMA user_version = " + std::to_string(newer));
  }
  try {
    Store store(file());
    FAIL() << "a newer schema was opened";
  } catch (const SchemaMismatch& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("schema version " + std::to_string(newer)), std::string::npos) << what;
    EXPECT_NE(what.find("version " + std::to_string(latest_schema_version())), std::string::npos)
        << what;
    EXPECT_NE(what.find(file().string()), std::string::npos) << what;
  }
  // Refused without touching the file.
  Database db(file());
  EXPECT_EQ(schema_version(db), newer);
}

TEST_F(MigrationTest, AnotherApplicationsDatabaseIsRefused) {
  {
    Database db(file());
    db.exec("PRAGMA application_id = 42; PRAGMA user_version = 1; CREATE TABLE t (x)");
  }
  try {
    Store store(file());
    FAIL() << "a foreign database was opened";
  } catch (const SchemaMismatch& e) {
    EXPECT_NE(std::string(e.what()).find("not a granular store"), std::string::npos) << e.what();
  }
}

TEST_F(MigrationTest, AFileThatIsNotADatabaseIsRefusedNamingIt) {
  {
    std::ofstream out(file(), std::ios::binary);
    out << std::string(4096, 'x');
  }
  try {
    Store store(file());
    FAIL() << "garbage opened as a database";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(file().string()), std::string::npos) << e.what();
  }
}

TEST_F(MigrationTest, MigrationsRunInOrderAndAFailingOneLeavesThePreviousVersion) {
  const Migration good[] = {
      {1, "table", "CREATE TABLE t (x INTEGER)"},
      {2, "row", "INSERT INTO t VALUES (2)"},
  };
  const Migration with_bad_third[] = {
      good[0],
      good[1],
      {3, "broken", "INSERT INTO t VALUES (3); INSERT INTO no_such_table VALUES (1)"},
  };
  Database db(file());
  try {
    migrate(db, with_bad_third);
    FAIL() << "a failing migration succeeded";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("migration 3 (broken)"), std::string::npos) << what;
    EXPECT_NE(what.find("no_such_table"), std::string::npos) << what;
  }
  EXPECT_EQ(schema_version(db), 2);
  // Migration 3 rolled back whole: its first statement left no row.
  EXPECT_EQ(db.pragma_int("SELECT count(*) FROM t"), 1);
  EXPECT_EQ(db.pragma_int("SELECT x FROM t"), 2);

  const Migration fixed[] = {good[0], good[1], {3, "fixed", "INSERT INTO t VALUES (3)"}};
  EXPECT_EQ(migrate(db, fixed), 1);
  EXPECT_EQ(schema_version(db), 3);
  EXPECT_EQ(db.pragma_int("SELECT sum(x) FROM t"), 5);
}

TEST_F(MigrationTest, AMigrationListWithAGapIsRefused) {
  const Migration gap[] = {{1, "a", "SELECT 1"}, {3, "c", "SELECT 1"}};
  Database db(file());
  EXPECT_THROW(migrate(db, gap), std::invalid_argument);
  EXPECT_EQ(schema_version(db), 0);
}

TEST_F(MigrationTest, ConcurrentOpenersMigrateAFreshFileOnce) {
  std::atomic<int> applied{0}, failures{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < 8; ++i) {
    threads.emplace_back([&] {
      try {
        Database db(file());
        applied += migrate(db);
      } catch (const std::exception& e) {
        ADD_FAILURE() << e.what();
        ++failures;
      }
    });
  }
  for (auto& t : threads)
    t.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(applied.load(), latest_schema_version());
}

TEST_F(MigrationTest, NestedUseOfOneCachedStatementIsRefused) {
  Database db(file());
  auto outer = db.query("SELECT 1");
  EXPECT_THROW(db.query("SELECT 1"), std::logic_error);
}

TEST_F(MigrationTest, TransactionRollsBackUnlessCommitted) {
  Database db(file());
  db.exec("CREATE TABLE t (x INTEGER)");
  {
    Transaction tx(db, TxMode::Immediate);
    db.query("INSERT INTO t VALUES (?)", 1)->run();
  }
  EXPECT_EQ(db.pragma_int("SELECT count(*) FROM t"), 0);
  {
    Transaction tx(db, TxMode::Immediate);
    db.query("INSERT INTO t VALUES (?)", 1)->run();
    tx.commit();
  }
  EXPECT_EQ(db.pragma_int("SELECT count(*) FROM t"), 1);
  EXPECT_FALSE(db.in_transaction());
}

}  // namespace
}  // namespace granular::db
