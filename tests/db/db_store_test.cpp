// The store's studies, runs, listings, reuse of identical runs, series, results and artifacts
// (db/store.hpp), on real SQLite files in a temporary folder.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <random>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "db/database.hpp"
#include "db/errors.hpp"
#include "db/store.hpp"
#include "tests/support/refusal.hpp"

namespace granular::db {
namespace {

namespace fs = std::filesystem;
using granular::testing::refusal;

std::string hash_of(std::uint64_t n) {
  char buf[65];
  std::snprintf(buf, sizeof buf, "%064llx", static_cast<unsigned long long>(n));
  return buf;
}

NewRun make_run(char shape_case, double span, std::uint64_t seed, std::uint64_t hash) {
  char name[64];
  std::snprintf(name, sizeof name, "%c-S%.3f-seed%llu", shape_case, span,
                static_cast<unsigned long long>(seed));
  const std::string text = std::string("granular-run/1\nshape_case=") + shape_case +
                           "\nsize_span=" + std::to_string(span) +
                           "\nseed=" + std::to_string(seed) + "\n";
  return NewRun{span, seed, name, hash_of(hash), text};
}

// A study of `runs` runs with hashes first_hash, first_hash + 1, ...
NewStudy make_study(const std::string& name, int runs, std::uint64_t first_hash,
                    const std::string& request_id = "") {
  NewStudy s;
  s.request_id = request_id;
  s.name = name;
  s.study_json = "{\"name\":\"" + name + "\",\"case\":\"A\"}";
  for (int i = 0; i < runs; ++i) {
    s.runs.push_back(make_run('A', 0.1 * (i / 2), 1 + i % 2, first_hash + i));
  }
  return s;
}

RunResult make_result(double q_over_p) {
  RunResult r;
  r.solid_fraction = {0.81, 0.01};
  r.q_over_p = {q_over_p, 0.02};
  r.p = {1.0, 0.05};
  r.coordination = {3.9, 0.1};
  r.floating_fraction = {0.12, 0.01};
  r.from_strain = 3.2;
  r.rows = 80;
  r.result_json = "{\"qOverP\":" + std::to_string(q_over_p) + "}";
  return r;
}

MetricRow make_row(std::int64_t step, double q_over_p) {
  MetricRow r;
  r.step = step;
  r.strain = 0.001 * static_cast<double>(step);
  r.time = 0.002 * static_cast<double>(step);
  r.q_over_p = q_over_p;
  r.nlgs_iterations = static_cast<int>(step) + 7;
  return r;
}

std::string sha(char c) {
  return std::string(64, c);
}

class StoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device rd;
    dir_ = fs::temp_directory_path() /
           ("granular-db-store-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
    fs::create_directories(dir_);
    store_ = std::make_unique<Store>(dir_ / "store.db");
  }
  void TearDown() override {
    store_.reset();
    fs::remove_all(dir_);
  }

  Store& store() { return *store_; }

  // Claims the next run as `worker` and completes it with `result`.
  std::string run_to_success(const std::string& worker, const RunResult& result, std::int64_t now) {
    const auto lease = store().claim_run(worker, 60'000, now);
    if (!lease) {
      ADD_FAILURE() << "nothing to claim";
      return "";
    }
    store().complete_run(lease->run_id, worker, result, now + 1);
    return lease->run_id;
  }

  fs::path dir_;
  std::unique_ptr<Store> store_;
};

TEST_F(StoreTest, SubmitCreatesAQueuedStudyWithItsRuns) {
  NewStudy s = make_study("sweep", 3, 100);
  s.runs[2].seed = std::numeric_limits<std::uint64_t>::max();
  s.max_attempts = 4;
  const SubmitOutcome out = store().submit_study(s, 1234);
  EXPECT_FALSE(out.existed);
  EXPECT_EQ(out.reused, 0);
  EXPECT_EQ(out.waiting, 0);
  EXPECT_TRUE(std::regex_match(out.study_id, std::regex("st-[0-9a-f]{16}"))) << out.study_id;
  ASSERT_EQ(out.run_ids.size(), 3u);
  for (const auto& id : out.run_ids) {
    EXPECT_TRUE(std::regex_match(id, std::regex("run-[0-9a-f]{16}"))) << id;
  }

  const auto study = store().get_study(out.study_id);
  ASSERT_TRUE(study);
  EXPECT_EQ(study->summary.name, "sweep");
  EXPECT_EQ(study->summary.created_at, 1234);
  EXPECT_EQ(study->summary.request_id, "");
  EXPECT_FALSE(study->summary.cancel_requested);
  EXPECT_EQ(study->summary.runs, (RunCounts{3, 0, 0, 0, 0}));
  EXPECT_EQ(study->summary.state, StudyState::Queued);
  EXPECT_EQ(study->study_json, s.study_json);

  for (int i = 0; i < 3; ++i) {
    const auto run = store().get_run(out.run_ids[i]);
    ASSERT_TRUE(run);
    EXPECT_EQ(run->study_id, out.study_id);
    EXPECT_EQ(run->ordinal, i);
    EXPECT_EQ(run->name, s.runs[i].name);
    EXPECT_EQ(run->seed, s.runs[i].seed);
    EXPECT_EQ(run->size_span, s.runs[i].size_span);
    EXPECT_EQ(run->params_hash, s.runs[i].params_hash);
    EXPECT_EQ(run->params_text, s.runs[i].params_text);
    EXPECT_EQ(run->state, RunState::Queued);
    EXPECT_EQ(run->attempts, 0);
    EXPECT_EQ(run->max_attempts, 4);
    EXPECT_EQ(run->created_at, 1234);
    EXPECT_FALSE(run->lease_owner);
    EXPECT_FALSE(run->started_at);
    EXPECT_FALSE(run->reused_from);
  }
}

TEST_F(StoreTest, SubmitIsIdempotentByRequestId) {
  const NewStudy s = make_study("once", 2, 200, "req-1");
  const SubmitOutcome first = store().submit_study(s, 10);
  const SubmitOutcome again = store().submit_study(s, 20);
  EXPECT_FALSE(first.existed);
  EXPECT_TRUE(again.existed);
  EXPECT_EQ(again.study_id, first.study_id);
  EXPECT_EQ(again.run_ids, first.run_ids);
  EXPECT_EQ(store().list_studies({}).items.size(), 1u);
  EXPECT_EQ(store().count_runs_by_state().total(), 2);
  EXPECT_EQ(store().get_study(first.study_id)->summary.request_id, "req-1");
}

TEST_F(StoreTest, ARequestIdReusedForAnotherStudyIsAConflict) {
  store().submit_study(make_study("one", 1, 300, "req-x"), 10);
  NewStudy other = make_study("two", 1, 301, "req-x");
  EXPECT_THROW(store().submit_study(other, 20), Conflict);
  EXPECT_EQ(store().list_studies({}).items.size(), 1u);
}

TEST_F(StoreTest, WithoutARequestIdEverySubmitCreatesAStudy) {
  const auto a = store().submit_study(make_study("same", 1, 400), 10);
  const auto b = store().submit_study(make_study("same", 1, 401), 10);
  EXPECT_NE(a.study_id, b.study_id);
  EXPECT_EQ(store().list_studies({}).items.size(), 2u);
}

TEST_F(StoreTest, SubmitRefusesBadValuesNamingThem) {
  NewStudy none = make_study("none", 0, 1);
  EXPECT_NE(refusal([&] { store().submit_study(none, 1); }).find("at least one run"),
            std::string::npos);
  NewStudy bad_hash = make_study("h", 2, 1);
  bad_hash.runs[1].params_hash = "XYZ";
  EXPECT_NE(refusal([&] { store().submit_study(bad_hash, 1); }).find("runs[1].params_hash"),
            std::string::npos);
  NewStudy attempts = make_study("a", 1, 1);
  attempts.max_attempts = 0;
  EXPECT_NE(refusal([&] { store().submit_study(attempts, 1); }).find("max_attempts"),
            std::string::npos);
  NewStudy span = make_study("s", 1, 1);
  span.runs[0].size_span = std::nan("");
  EXPECT_NE(refusal([&] { store().submit_study(span, 1); }).find("runs[0].size_span"),
            std::string::npos);
  NewStudy json = make_study("j", 1, 1);
  json.study_json.clear();
  EXPECT_NE(refusal([&] { store().submit_study(json, 1); }).find("study_json"), std::string::npos);
  EXPECT_TRUE(store().list_studies({}).items.empty());
}

TEST_F(StoreTest, AnIdenticalSucceededRunIsReusedWithItsResult) {
  const auto first = store().submit_study(make_study("first", 1, 500), 10);
  const auto lease = store().claim_run("w1", 60'000, 20);
  ASSERT_TRUE(lease);
  const MetricRow rows[] = {make_row(0, 0.1), make_row(10, 0.3)};
  store().append_metrics(lease->run_id, "w1", rows, 30);
  store().put_artifact(lease->run_id, "archive", "/archive/a.h5", 1000, sha('a'), 40);
  store().put_artifact(lease->run_id, "checkpoint", "/ck/a.bin", 10, sha('c'), 40);
  store().complete_run(lease->run_id, "w1", make_result(0.42), 50);

  // One run identical to the finished one, one new.
  NewStudy second = make_study("second", 2, 500);
  const auto out = store().submit_study(second, 60);
  EXPECT_EQ(out.reused, 1);
  EXPECT_EQ(out.waiting, 0);
  const auto copy = store().get_run(out.run_ids[0]);
  ASSERT_TRUE(copy);
  EXPECT_EQ(copy->state, RunState::Succeeded);
  EXPECT_EQ(copy->reused_from, first.run_ids[0]);
  EXPECT_EQ(copy->attempts, 0);
  EXPECT_EQ(copy->finished_at, 60);
  const auto result = store().result(copy->id);
  ASSERT_TRUE(result);
  EXPECT_EQ(result->q_over_p.mean, 0.42);
  EXPECT_EQ(result->result_json, make_result(0.42).result_json);
  // The archive is shared; the checkpoint belongs to the run that made it.
  const auto artifacts = store().list_artifacts(copy->id);
  ASSERT_EQ(artifacts.size(), 1u);
  EXPECT_EQ(artifacts[0].kind, "archive");
  EXPECT_EQ(artifacts[0].path, "/archive/a.h5");
  const auto series = store().series(copy->id);
  ASSERT_EQ(series.size(), 2u);
  EXPECT_EQ(series[1].q_over_p, 0.3);
  EXPECT_EQ(store().get_run(out.run_ids[1])->state, RunState::Queued);
  EXPECT_EQ(store().get_study(out.study_id)->summary.runs, (RunCounts{1, 0, 1, 0, 0}));
  EXPECT_EQ(store().get_study(out.study_id)->summary.state, StudyState::Running);

  // Only the new run is left to compute.
  const auto next = store().claim_run("w1", 60'000, 70);
  ASSERT_TRUE(next);
  EXPECT_EQ(next->run_id, out.run_ids[1]);
  EXPECT_FALSE(store().claim_run("w1", 60'000, 70));

  // A copy of the copy points at the run that computed it.
  const auto third = store().submit_study(make_study("third", 1, 500), 80);
  EXPECT_EQ(store().get_run(third.run_ids[0])->reused_from, first.run_ids[0]);
}

TEST_F(StoreTest, AnIdenticalRunInFlightIsWaitedForAndCompletesWithIt) {
  const auto first = store().submit_study(make_study("first", 1, 600), 10);
  const auto second = store().submit_study(make_study("second", 1, 600), 20);
  EXPECT_EQ(second.waiting, 1);
  EXPECT_EQ(second.reused, 0);
  const auto waiter = store().get_run(second.run_ids[0]);
  EXPECT_EQ(waiter->state, RunState::Queued);
  EXPECT_EQ(waiter->reused_from, first.run_ids[0]);

  // The waiting run is never handed out: one computation for both.
  const auto lease = store().claim_run("w1", 60'000, 30);
  ASSERT_TRUE(lease);
  EXPECT_EQ(lease->run_id, first.run_ids[0]);
  EXPECT_FALSE(store().claim_run("w2", 60'000, 31));
  // While it waits, it shows the series of the run it waits for.
  const MetricRow rows[] = {make_row(0, 0.2)};
  store().append_metrics(lease->run_id, "w1", rows, 32);
  EXPECT_EQ(store().series(second.run_ids[0]).size(), 1u);

  // A third identical submission while the first runs also waits for the first.
  const auto third = store().submit_study(make_study("third", 1, 600), 35);
  EXPECT_EQ(store().get_run(third.run_ids[0])->reused_from, first.run_ids[0]);

  store().complete_run(lease->run_id, "w1", make_result(0.5), 40);
  for (const auto* s : {&second, &third}) {
    const auto done = store().get_run(s->run_ids[0]);
    EXPECT_EQ(done->state, RunState::Succeeded);
    EXPECT_EQ(done->reused_from, first.run_ids[0]);
    EXPECT_EQ(done->finished_at, 40);
    ASSERT_TRUE(store().result(done->id));
    EXPECT_EQ(store().result(done->id)->q_over_p.mean, 0.5);
    EXPECT_EQ(store().get_study(s->study_id)->summary.state, StudyState::Succeeded);
  }
}

TEST_F(StoreTest, AWaitingRunComputesItselfWhenTheRunItWaitsForFails) {
  NewStudy one = make_study("first", 1, 700);
  one.max_attempts = 1;
  const auto first = store().submit_study(one, 10);
  const auto second = store().submit_study(make_study("second", 1, 700), 20);
  const auto lease = store().claim_run("w1", 60'000, 30);
  ASSERT_EQ(lease->run_id, first.run_ids[0]);
  EXPECT_EQ(store().fail_run(lease->run_id, "w1", "solver diverged", 40), RunState::Failed);

  const auto waiter = store().get_run(second.run_ids[0]);
  EXPECT_EQ(waiter->state, RunState::Queued);
  EXPECT_FALSE(waiter->reused_from);
  const auto next = store().claim_run("w2", 60'000, 50);
  ASSERT_TRUE(next);
  EXPECT_EQ(next->run_id, second.run_ids[0]);
}

TEST_F(StoreTest, AWaitingRunComputesItselfWhenTheRunItWaitsForIsCancelled) {
  const auto first = store().submit_study(make_study("first", 1, 800), 10);
  const auto second = store().submit_study(make_study("second", 1, 800), 20);
  EXPECT_EQ(store().cancel_study(first.study_id, 30), 1);
  EXPECT_FALSE(store().get_run(second.run_ids[0])->reused_from);
  const auto next = store().claim_run("w1", 60'000, 40);
  ASSERT_TRUE(next);
  EXPECT_EQ(next->run_id, second.run_ids[0]);
}

TEST_F(StoreTest, ListingWalksEveryOneOf2500StudiesExactlyOnce) {
  std::set<std::string> submitted;
  for (int i = 0; i < 2500; ++i) {
    // Four studies per millisecond: the id breaks the ties of created_at.
    submitted.insert(store().submit_study(make_study("s", 1, 10'000 + i), i / 4).study_id);
  }
  ASSERT_EQ(submitted.size(), 2500u);
  std::vector<StudySummary> seen;
  ListQuery q;
  q.page_size = 100;
  int pages = 0;
  for (;;) {
    const auto page = store().list_studies(q);
    ++pages;
    ASSERT_LE(page.items.size(), 100u);
    seen.insert(seen.end(), page.items.begin(), page.items.end());
    if (page.next_page_token.empty()) break;
    ASSERT_LT(pages, 100) << "the listing does not end";
    q.page_token = page.next_page_token;
  }
  EXPECT_EQ(pages, 25);
  ASSERT_EQ(seen.size(), 2500u);
  std::set<std::string> ids;
  for (const auto& s : seen)
    ids.insert(s.id);
  EXPECT_EQ(ids, submitted);
  for (std::size_t i = 1; i < seen.size(); ++i) {
    const auto& a = seen[i - 1];
    const auto& b = seen[i];
    EXPECT_TRUE(a.created_at > b.created_at || (a.created_at == b.created_at && a.id > b.id))
        << "not newest first at " << i;
  }
}

TEST_F(StoreTest, ListingFiltersByStateAndName) {
  const auto queued = store().submit_study(make_study("alpha", 2, 900), 10);
  const auto running = store().submit_study(make_study("sweep two", 2, 910), 20);
  const auto cancelled = store().submit_study(make_study("alpha", 1, 920), 30);
  store().cancel_study(cancelled.study_id, 35);
  // The oldest queued run is the first study's: claim both of its runs, then one of the next.
  store().claim_run("w", 60'000, 40);
  store().claim_run("w", 60'000, 40);
  store().claim_run("w", 60'000, 40);
  ASSERT_EQ(store().get_study(queued.study_id)->summary.state, StudyState::Running);
  ASSERT_EQ(store().get_study(running.study_id)->summary.state, StudyState::Running);
  const auto newer = store().submit_study(make_study("alpha", 1, 930), 50);

  const auto ids = [&](const std::string& filter) {
    ListQuery q;
    q.filter = filter;
    std::vector<std::string> out;
    for (const auto& s : store().list_studies(q).items)
      out.push_back(s.id);
    return out;
  };
  EXPECT_EQ(ids("state=RUNNING"), (std::vector{running.study_id, queued.study_id}));
  EXPECT_EQ(ids("state=CANCELLED"), (std::vector{cancelled.study_id}));
  EXPECT_EQ(ids("state=QUEUED"), (std::vector{newer.study_id}));
  EXPECT_EQ(ids("name=\"sweep two\""), (std::vector{running.study_id}));
  EXPECT_EQ(ids("name=alpha"), (std::vector{newer.study_id, cancelled.study_id, queued.study_id}));
  EXPECT_EQ(ids(" name=alpha  AND state=RUNNING "), (std::vector{queued.study_id}));
  EXPECT_TRUE(ids("state=FAILED").empty());

  // Paging keeps the filter.
  ListQuery q;
  q.filter = "name=alpha";
  q.page_size = 1;
  std::vector<std::string> walked;
  for (int pages = 0;; ++pages) {
    ASSERT_LT(pages, 10) << "the listing does not end";
    const auto page = store().list_studies(q);
    for (const auto& s : page.items)
      walked.push_back(s.id);
    if (page.next_page_token.empty()) break;
    q.page_token = page.next_page_token;
  }
  EXPECT_EQ(walked, ids("name=alpha"));
}

TEST_F(StoreTest, BadFiltersAndTokensAreRefusedNamingThem) {
  store().submit_study(make_study("a", 1, 1), 1);
  store().submit_study(make_study("b", 1, 2), 2);
  const auto refused = [&](const std::string& filter) {
    ListQuery q;
    q.filter = filter;
    return refusal([&] { store().list_studies(q); });
  };
  EXPECT_NE(refused("colour=red").find("unknown key \"colour\""), std::string::npos);
  EXPECT_NE(refused("state=DONE").find("DONE"), std::string::npos);
  EXPECT_NE(refused("state").find("\"state\""), std::string::npos);
  EXPECT_NE(refused("state=QUEUED OR name=a").find("OR"), std::string::npos);
  EXPECT_NE(refused("name=\"open").find("unterminated"), std::string::npos);
  EXPECT_NE(refused("state=QUEUED AND state=RUNNING").find("twice"), std::string::npos);
  EXPECT_NE(refused("state=QUEUED AND").find("AND"), std::string::npos);

  ListQuery bad;
  bad.page_token = "not-a-token";
  EXPECT_NE(refusal([&] { store().list_studies(bad); }).find("page_token"), std::string::npos);
  ListQuery first;
  first.page_size = 1;
  ListQuery other_filter;
  other_filter.page_token = store().list_studies(first).next_page_token;
  ASSERT_FALSE(other_filter.page_token.empty());
  other_filter.filter = "name=a";
  EXPECT_NE(refusal([&] { store().list_studies(other_filter); }).find("another filter"),
            std::string::npos);
  ListQuery negative;
  negative.page_size = -1;
  EXPECT_NE(refusal([&] { store().list_studies(negative); }).find("page_size"), std::string::npos);
}

TEST_F(StoreTest, PageSizeDefaultsTo50AndIsCappedAt1000) {
  for (int i = 0; i < 1001; ++i)
    store().submit_study(make_study("s", 1, 20'000 + i), i);
  EXPECT_EQ(store().list_studies({}).items.size(), 50u);
  ListQuery big;
  big.page_size = 5000;
  const auto page = store().list_studies(big);
  EXPECT_EQ(page.items.size(), 1000u);
  EXPECT_FALSE(page.next_page_token.empty());
}

TEST_F(StoreTest, ListRunsPagesInOrdinalOrderAndFilters) {
  const auto s = store().submit_study(make_study("runs", 7, 1100), 10);
  const auto other = store().submit_study(make_study("other", 2, 1200), 11);
  store().claim_run("w", 60'000, 20);  // ordinal 0 of the first study
  ListQuery q;
  q.page_size = 3;
  std::vector<std::string> walked;
  std::string first_token;
  for (int pages = 0;; ++pages) {
    ASSERT_LT(pages, 10) << "the listing does not end";
    const auto page = store().list_runs(s.study_id, q);
    for (const auto& r : page.items)
      walked.push_back(r.id);
    if (page.next_page_token.empty()) break;
    if (first_token.empty()) first_token = page.next_page_token;
    q.page_token = page.next_page_token;
  }
  EXPECT_EQ(walked, s.run_ids);

  ListQuery running;
  running.filter = "state=RUNNING";
  const auto page = store().list_runs(s.study_id, running);
  ASSERT_EQ(page.items.size(), 1u);
  EXPECT_EQ(page.items[0].id, s.run_ids[0]);
  ListQuery named;
  named.filter = "name=A-S0.100-seed1";
  ASSERT_EQ(store().list_runs(s.study_id, named).items.size(), 1u);
  EXPECT_EQ(store().list_runs(s.study_id, named).items[0].ordinal, 2);

  ListQuery foreign;
  foreign.page_size = 3;
  foreign.page_token = first_token;
  EXPECT_NE(refusal([&] { store().list_runs(other.study_id, foreign); }).find("another study"),
            std::string::npos);
  EXPECT_THROW(store().list_runs("st-0000000000000000", {}), NotFound);
}

TEST_F(StoreTest, FindRunByName) {
  const auto s = store().submit_study(make_study("names", 4, 1300), 10);
  const auto run = store().find_run_by_name(s.study_id, "A-S0.100-seed2");
  ASSERT_TRUE(run);
  EXPECT_EQ(run->id, s.run_ids[3]);
  EXPECT_FALSE(store().find_run_by_name(s.study_id, "B-S0.100-seed2"));
}

TEST_F(StoreTest, StudyStateFollowsItsRuns) {
  NewStudy two = make_study("states", 2, 1400);
  two.max_attempts = 1;
  const auto s = store().submit_study(two, 10);
  const auto state = [&] { return store().get_study(s.study_id)->summary.state; };
  EXPECT_EQ(state(), StudyState::Queued);
  const auto a = store().claim_run("w", 60'000, 20);
  EXPECT_EQ(state(), StudyState::Running);
  store().complete_run(a->run_id, "w", make_result(0.4), 30);
  EXPECT_EQ(state(), StudyState::Running);  // one done, one queued
  const auto b = store().claim_run("w", 60'000, 40);
  store().fail_run(b->run_id, "w", "boom", 50);
  EXPECT_EQ(state(), StudyState::Failed);
  EXPECT_EQ(store().get_study(s.study_id)->summary.runs, (RunCounts{0, 0, 1, 1, 0}));

  const auto ok = store().submit_study(make_study("ok", 1, 1410), 60);
  run_to_success("w", make_result(0.3), 70);
  EXPECT_EQ(store().get_study(ok.study_id)->summary.state, StudyState::Succeeded);

  const auto c = store().submit_study(make_study("cancelled", 2, 1420), 80);
  store().claim_run("w", 60'000, 90);
  store().cancel_study(c.study_id, 100);
  const auto cs = store().get_study(c.study_id)->summary;
  EXPECT_TRUE(cs.cancel_requested);
  EXPECT_EQ(cs.state, StudyState::Running);  // until its running run stops
  EXPECT_EQ(cs.runs, (RunCounts{0, 1, 0, 0, 1}));
}

TEST_F(StoreTest, UnknownIdsAreNotFound) {
  const std::string study = "st-0123456789abcdef", run = "run-0123456789abcdef";
  EXPECT_FALSE(store().get_study(study));
  EXPECT_FALSE(store().get_run(run));
  EXPECT_THROW(store().cancel_study(study, 1), NotFound);
  EXPECT_THROW(store().results_of_study(study), NotFound);
  EXPECT_THROW(store().heartbeat(run, "w", 1000, 0.0, 1), NotFound);
  EXPECT_THROW(store().series(run), NotFound);
  EXPECT_THROW(store().result(run), NotFound);
  EXPECT_THROW(store().list_artifacts(run), NotFound);
  EXPECT_THROW(store().put_artifact(run, "archive", "/a", 1, sha('a'), 1), NotFound);
  EXPECT_THROW(store().append_metrics(run, "w", {}, 1), NotFound);
  EXPECT_THROW(store().run_cancelled(run, "w", 1), NotFound);
  try {
    store().cancel_study(study, 1);
  } catch (const NotFound& e) {
    EXPECT_NE(std::string(e.what()).find(study), std::string::npos) << e.what();
  }
}

TEST_F(StoreTest, ArtifactsAreReplacedByKind) {
  const auto s = store().submit_study(make_study("art", 1, 1500), 10);
  const std::string run = s.run_ids[0];
  EXPECT_FALSE(store().get_artifact(run, "archive"));
  store().put_artifact(run, "archive", "/a/1.h5", 100, sha('1'), 20);
  store().put_artifact(run, "checkpoint", "/c/1.bin", 5, sha('2'), 21);
  store().put_artifact(run, "archive", "/a/2.h5", 200, sha('3'), 22);
  const auto archive = store().get_artifact(run, "archive");
  ASSERT_TRUE(archive);
  EXPECT_EQ(archive->path, "/a/2.h5");
  EXPECT_EQ(archive->size, 200);
  EXPECT_EQ(archive->sha256, sha('3'));
  EXPECT_EQ(archive->created_at, 22);
  const auto all = store().list_artifacts(run);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].kind, "archive");
  EXPECT_EQ(all[1].kind, "checkpoint");
  EXPECT_NE(
      refusal([&] { store().put_artifact(run, "archive", "/a", 1, "abc", 1); }).find("sha256"),
      std::string::npos);
  EXPECT_NE(
      refusal([&] { store().put_artifact(run, "archive", "/a", -1, sha('1'), 1); }).find("size"),
      std::string::npos);
}

TEST_F(StoreTest, ReappendedStepsAreReplacedNotDuplicatedAndTheSeriesIsByStep) {
  const auto s = store().submit_study(make_study("metrics", 1, 1600), 10);
  const auto lease = store().claim_run("w", 60'000, 20);
  const std::string run = lease->run_id;
  const MetricRow first[] = {make_row(0, 0.1), make_row(10, 0.2), make_row(20, 0.3)};
  store().append_metrics(run, "w", first, 30);
  // A resumed run sends 10 and 20 again (other values), then new steps out of order.
  MetricRow again[] = {make_row(20, 0.35), make_row(10, 0.25), make_row(40, 0.5),
                       make_row(30, 0.45)};
  again[2].kinetic_energy = std::numeric_limits<double>::quiet_NaN();
  again[2].wall_shear = std::numeric_limits<double>::infinity();
  store().append_metrics(run, "w", again, 40);

  const auto all = store().series(run);
  ASSERT_EQ(all.size(), 5u);
  const std::int64_t steps[] = {0, 10, 20, 30, 40};
  const double qp[] = {0.1, 0.25, 0.35, 0.45, 0.5};
  for (std::size_t i = 0; i < all.size(); ++i) {
    EXPECT_EQ(all[i].step, steps[i]);
    EXPECT_EQ(all[i].q_over_p, qp[i]);
    EXPECT_EQ(all[i].nlgs_iterations, steps[i] + 7);
    EXPECT_EQ(all[i].strain, 0.001 * static_cast<double>(steps[i]));
  }
  EXPECT_TRUE(std::isnan(all[4].kinetic_energy));
  EXPECT_EQ(all[4].wall_shear, std::numeric_limits<double>::infinity());

  const auto window = store().series(run, 10, 2);
  ASSERT_EQ(window.size(), 2u);
  EXPECT_EQ(window[0].step, 10);
  EXPECT_EQ(window[1].step, 20);
  EXPECT_TRUE(store().series(run, 41).empty());
  EXPECT_NE(refusal([&] { store().series(run, 0, 0); }).find("limit"), std::string::npos);

  // Counted on a connection of its own, not through the store.
  Database raw(dir_ / "store.db");
  auto q = raw.query("SELECT count(*) FROM metrics WHERE run_id = ?", run);
  ASSERT_TRUE(q->step());
  EXPECT_EQ(q->int64(0), 5);
}

TEST_F(StoreTest, ResultsOfAStudyGiveCaseSpanAndSeedOfEveryRun) {
  NewStudy s;
  s.name = "table";
  s.study_json = "{}";
  s.runs = {make_run('B', 0.0, 1, 1700), make_run('B', 0.5, 1, 1701),
            make_run('B', 0.5, std::numeric_limits<std::uint64_t>::max(), 1702)};
  const auto out = store().submit_study(s, 10);
  run_to_success("w", make_result(0.31), 20);  // ordinal 0
  const auto rows = store().results_of_study(out.study_id);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].run_id, out.run_ids[0]);
  EXPECT_EQ(rows[0].shape_case, "B");
  EXPECT_EQ(rows[0].size_span, 0.0);
  EXPECT_EQ(rows[0].seed, 1u);
  EXPECT_EQ(rows[0].state, RunState::Succeeded);
  ASSERT_TRUE(rows[0].result);
  EXPECT_EQ(rows[0].result->q_over_p.mean, 0.31);
  EXPECT_EQ(rows[0].result->solid_fraction.mean, 0.81);
  EXPECT_EQ(rows[0].result->rows, 80);
  EXPECT_EQ(rows[0].result->from_strain, 3.2);
  EXPECT_EQ(rows[1].size_span, 0.5);
  EXPECT_EQ(rows[1].state, RunState::Queued);
  EXPECT_FALSE(rows[1].result);
  EXPECT_EQ(rows[2].seed, std::numeric_limits<std::uint64_t>::max());
  EXPECT_EQ(rows[2].name, "B-S0.500-seed18446744073709551615");
}

TEST_F(StoreTest, CountRunsByStateAddsUpEveryStudy) {
  NewStudy a = make_study("a", 3, 1800);
  a.max_attempts = 1;
  store().submit_study(a, 10);
  const auto b = store().submit_study(make_study("b", 2, 1810), 11);
  run_to_success("w", make_result(0.3), 20);
  const auto failing = store().claim_run("w", 60'000, 30);
  store().fail_run(failing->run_id, "w", "boom", 31);
  store().claim_run("w", 60'000, 40);
  store().cancel_study(b.study_id, 50);
  EXPECT_EQ(store().count_runs_by_state(), (RunCounts{0, 1, 1, 1, 2}));
}

TEST_F(StoreTest, RegisteringAgainUpdatesTheWorker) {
  store().register_worker("w1", "node-1", 4, 10);
  store().register_worker("w2", "node-2", 1, 11);
  store().register_worker("w1", "node-9", 8, 20);
  const auto workers = store().list_workers();
  ASSERT_EQ(workers.size(), 2u);
  EXPECT_EQ(workers[0].id, "w1");
  EXPECT_EQ(workers[0].host, "node-9");
  EXPECT_EQ(workers[0].slots, 8);
  EXPECT_EQ(workers[0].registered_at, 10);
  EXPECT_EQ(workers[0].last_seen, 20);
  store().submit_study(make_study("s", 1, 1900), 30);
  store().claim_run("w2", 1000, 40);
  EXPECT_EQ(store().list_workers()[1].last_seen, 40);
  EXPECT_NE(refusal([&] { store().register_worker("w3", "h", 0, 1); }).find("slots"),
            std::string::npos);
}

// Not a timed assertion: prints what listing and reading cost with 10 000 stored runs.
TEST_F(StoreTest, PerformanceWith10000StoredRuns) {
  using Clock = std::chrono::steady_clock;
  const auto ms = [](Clock::duration d) {
    return std::chrono::duration<double, std::milli>(d).count();
  };
  const auto t0 = Clock::now();
  const auto big = store().submit_study(make_study("big", 5000, 1'000'000), 1);
  for (int i = 0; i < 50; ++i)
    store().submit_study(make_study("s", 100, 2'000'000 + 100 * i), 2 + i);
  const double submit_ms = ms(Clock::now() - t0);
  ASSERT_EQ(store().count_runs_by_state().total(), 10'000);
  for (int i = 0; i < 200; ++i)
    store().claim_run("w", 60'000, 100);

  constexpr int kReps = 200;
  const auto time = [&](auto&& f) {
    f();  // warm: prepare the statements
    const auto start = Clock::now();
    for (int i = 0; i < kReps; ++i)
      f();
    return ms(Clock::now() - start) / kReps;
  };
  const double list_ms = time([&] { ASSERT_EQ(store().list_studies({}).items.size(), 50u); });
  ListQuery running;
  running.filter = "state=RUNNING";
  const double list_running_ms = time([&] { store().list_studies(running); });
  const double get_ms = time([&] {
    const auto s = store().get_study(big.study_id);
    ASSERT_EQ(s->summary.runs.total(), 5000);
  });
  const double runs_ms = time([&] { store().list_runs(big.study_id, {}); });
  const double counts_ms = time([&] { store().count_runs_by_state(); });
  std::cout << "[perf] submit 10 000 runs in 51 studies: " << submit_ms << " ms\n"
            << "[perf] list_studies first page (50): " << list_ms << " ms\n"
            << "[perf] list_studies state=RUNNING first page: " << list_running_ms << " ms\n"
            << "[perf] get_study of a 5 000-run study: " << get_ms << " ms\n"
            << "[perf] list_runs first page (50) of it: " << runs_ms << " ms\n"
            << "[perf] count_runs_by_state: " << counts_ms << " ms\n";
}

}  // namespace
}  // namespace granular::db
