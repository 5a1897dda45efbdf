// The chaos soak: many tiny runs on the real server and several `granular-worker serve`
// processes while, every few seconds for a bounded time, a random worker or the server is
// killed with SIGKILL and started again (same id, same folders, same port, as systemd would).
// At the end every run has succeeded exactly once, every archive's checksum and layout verify,
// and every run's series is whole and unduplicated, in the store as in its archive.
//
// Its size comes from the environment: GRANULAR_SOAK_RUNS (default 40), GRANULAR_SOAK_SECONDS
// of chaos (default 60), GRANULAR_SOAK_WORKERS (default 3), GRANULAR_SOAK_SEED (default 1);
// GRANULAR_SOAK_FULL=1 makes it 300 runs, 600 s, 4 workers. The test command runs the reduced
// size (label "soak"); the full one is `GRANULAR_SOAK_FULL=1 ctest --test-dir build -L soak`.
#include <gtest/gtest.h>

#include <cstdlib>
#include <map>
#include <random>
#include <set>
#include <thread>

#include "archive/verify.hpp"
#include "study/sha256.hpp"
#include "tests/integration/support/harness.hpp"

namespace granular::integration {
namespace {

int env_int(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? std::atoi(v) : fallback;
}

std::string sha256_of_file(const fs::path& path) {
  return sha256_hex(read_text(path));
}

class ChaosSoak : public ServiceTest {};

TEST_F(ChaosSoak, EveryRunSucceedsOnceWithWholeArchivesAndSeriesThroughRandomKills) {
  const bool full = env_int("GRANULAR_SOAK_FULL", 0) != 0;
  const int runs = env_int("GRANULAR_SOAK_RUNS", full ? 300 : 40);
  const int chaos_seconds = env_int("GRANULAR_SOAK_SECONDS", full ? 600 : 60);
  const int workers = env_int("GRANULAR_SOAK_WORKERS", full ? 4 : 3);
  std::mt19937_64 rng(static_cast<std::uint64_t>(env_int("GRANULAR_SOAK_SEED", 1)));
  std::printf("chaos soak: %d runs, %d workers, %d s of kills\n", runs, workers, chaos_seconds);

  ServerOptions options;
  options.lease_seconds = 3;
  options.heartbeat_seconds = 0.5;
  options.max_attempts = 100;  // kills are not the runs' fault: none may run out of attempts
  ASSERT_NO_FATAL_FAILURE(start_server(options));
  std::vector<std::string> ids;
  for (int k = 1; k <= workers; ++k) {
    ids.push_back(std::string("w").append(std::to_string(k)));
    start_worker(ids.back());
  }
  // 60 grains of two sizes and shapes (S = 0.5, lambda 1 to 2) to 3 % strain, a row every
  // 0.5 %, a checkpoint every 1 %: seconds each. Not equal disks: 30 % of samples of 50 equal
  // disks diverge in compression and fail by run health (docs/protocol.md, step 3).
  std::string seeds;
  for (int s = 1; s <= runs; ++s) {
    if (s > 1) seeds += ',';
    seeds += std::to_string(s);
  }
  const double target = 0.03, every = 0.005;
  const v1::SubmitStudyResponse submitted = submit(
      R"({"name": "soak", "case": "A", "sizeSpans": [0.5], "lambdaMax": 2, "particles": 60,)"
      R"( "inertialNumber": 0.02, "targetStrain": 0.03, "seeds": [)" +
          seeds + R"(], "output": {"outputEveryStrain": 0.005, "checkpointEveryStrain": 0.01}})",
      "soak-1");
  ASSERT_EQ(submitted.run_count(), runs);
  const std::string study_id = submitted.study().id();

  // The chaos: a kill every 2 to 5 s; one in four is the server's.
  int server_kills = 0, worker_kills = 0;
  const auto chaos_end = std::chrono::steady_clock::now() + std::chrono::seconds(chaos_seconds);
  std::uniform_real_distribution<double> pause(2.0, 5.0), coin(0.0, 1.0);
  while (std::chrono::steady_clock::now() < chaos_end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(std::llround(pause(rng) * 1000)));
    if (coin(rng) < 0.25) {
      server().kill9();
      ++server_kills;
      std::this_thread::sleep_for(std::chrono::milliseconds(std::llround(coin(rng) * 2000)));
      ASSERT_NO_FATAL_FAILURE(server().start());
    } else {
      const std::string& id =
          ids[std::uniform_int_distribution<std::size_t>(0, ids.size() - 1)(rng)];
      worker(id).kill9();
      ++worker_kills;
      std::this_thread::sleep_for(std::chrono::milliseconds(std::llround(coin(rng) * 1000)));
      start_worker(id);  // the latest process of that name is the one worker(id) finds next
    }
    if (ended(get_study(study_id))) break;
  }
  std::printf("chaos soak: %d server kills, %d worker kills\n", server_kills, worker_kills);

  const v1::StudyRecord study = wait_study_ended(study_id, std::chrono::seconds(60 + 6 * runs));
  EXPECT_EQ(study.state(), v1::RUN_STATE_SUCCEEDED) << study.ShortDebugString();
  EXPECT_EQ(study.counts().succeeded(), runs);

  // Exactly once: one result per run, one completion per run in the server's log.
  const fs::path db = server().db_path();
  EXPECT_EQ(query_db(db, "SELECT count(*) FROM results")[0][0], std::to_string(runs));
  const std::string log = server().log();
  int attempts = 0;
  for (const v1::RunRecord& r : list_runs(study_id)) {
    SCOPED_TRACE(r.name() + " " + r.id());
    attempts += r.attempts();
    EXPECT_EQ(r.state(), v1::RUN_STATE_SUCCEEDED);
    EXPECT_EQ(count_of(log, "run " + r.id() + " completed by"), 1);

    // The series: strictly increasing, every interval once, up to the target.
    const std::vector<v1::MetricRow> rows = series(r.id());
    ASSERT_FALSE(rows.empty());
    for (std::size_t i = 1; i < rows.size(); ++i) {
      EXPECT_GT(rows[i].step(), rows[i - 1].step()) << "row " << i;
      EXPECT_GT(rows[i].strain(), rows[i - 1].strain()) << "row " << i;
    }
    EXPECT_NEAR(double(rows.size()), target / every, 1.5);

    // The archive: as recorded, valid, complete, of this run, with the store's rows.
    const auto artifact = query_db(db, "SELECT path, sha256 FROM artifacts WHERE run_id = '" +
                                           r.id() + "' AND kind = 'archive'");
    ASSERT_EQ(artifact.size(), 1u);
    EXPECT_EQ(sha256_of_file(artifact[0][0]), artifact[0][1]);
    archive::ArchiveSummary summary;
    ASSERT_NO_THROW(summary = archive::verify(artifact[0][0]));
    EXPECT_TRUE(summary.complete);
    EXPECT_EQ(summary.header.params_hash, r.params_hash());
    const std::vector<SeriesRow> archived = archive::Reader::open(artifact[0][0]).series();
    ASSERT_EQ(archived.size(), rows.size());
    for (std::size_t i = 0; i < rows.size(); ++i) {
      SCOPED_TRACE("row " + std::to_string(i));
      EXPECT_EQ(archived[i].step, rows[i].step());
      EXPECT_EQ(archived[i].strain, rows[i].strain());
      EXPECT_EQ(archived[i].q_over_p, rows[i].q_over_p());
      EXPECT_EQ(archived[i].solid_fraction, rows[i].solid_fraction());
      EXPECT_EQ(archived[i].coordination, rows[i].coordination());
      EXPECT_EQ(archived[i].nlgs_iterations, rows[i].nlgs_iterations());
    }
  }
  std::printf("chaos soak: %d attempts for %d runs\n", attempts, runs);
}

}  // namespace
}  // namespace granular::integration
