// The hot rows of the accelerated solve (engine/hot_rows.hpp): which rows are marked, when,
// and that a solve with them solves the problem the solve without them does, deterministically.
// The settled packing's steps pass the share rule with a fraction of 0.2, not with 0.05, so the
// solves below take 0.2.
#include "engine/hot_rows.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "engine/world.hpp"
#include "tests/support/settled_packing.hpp"

namespace granular {
namespace {

using nlgs_detail::HotRows;

SolverRow row(std::uint32_t a, std::uint32_t b) {
  SolverRow r{};
  r.ba = a;
  r.bb = b;
  r.nx = 0.0;
  r.ny = 1.0;
  r.w = make_delassus(1.0, 0.0, 1.0);
  r.mu = 0.4;
  return r;
}

std::vector<SolverBody> movable(std::size_t n) {
  return std::vector<SolverBody>(n, SolverBody{0.0, 0.0, 0.0, 1.0, 1.0, 1.0});
}

// Bodies 0..9 in a chain (row i joins i and i + 1), and body 10, a wall free to move, under 70
// rows of its own to bodies 11..80.
TEST(HotRows, MarksTheLargestChangesAndTheRowsSharingABodyWithThem) {
  std::vector<SolverRow> rows;
  for (std::uint32_t i = 0; i < 9; ++i)
    rows.push_back(row(i, i + 1));
  for (std::uint32_t i = 11; i < 81; ++i)
    rows.push_back(row(10, i));
  ASSERT_GT(70, nlgs_detail::kWallRows);
  HotRows hot;
  const std::vector<SolverBody> bodies = movable(81);
  hot.reset(rows, bodies);
  hot.remember(rows);
  // Changes: row 4 the largest, then the wall's row to body 40 (row 9 + 29 = 38), then
  // small ones everywhere else.
  for (SolverRow& r : rows)
    r.rn = 1e-6;
  rows[4].rn = 1.0;
  rows[38].rt = 0.5;
  // A fraction between 1 and 2 rows of the 79: the two largest changes pass the threshold
  // (the one ranked at 1 - fraction), nothing smaller does.
  hot.select(rows, 1.5 / double(rows.size()));
  std::set<std::uint32_t> got(hot.marked().begin(), hot.marked().end());
  // Row 4 joins bodies 4 and 5, which rows 3 and 5 touch; row 38 joins the wall (which does not
  // pass the mark on) and body 40, which touches no other row.
  EXPECT_EQ(got, (std::set<std::uint32_t>{3, 4, 5, 38}));
  // Ascending, as the sweeps visit them.
  EXPECT_TRUE(std::is_sorted(hot.marked().begin(), hot.marked().end()));

  // A fraction below one row of the 79 takes the largest change alone, which carries 0.8 of
  // the whole (1 of 1.25 and the small ones), below kHotShare: nothing is marked.
  ASSERT_LT(1.0 / 1.25, nlgs_detail::kHotShare);
  hot.select(rows, 0.5 / double(rows.size()));
  EXPECT_TRUE(hot.marked().empty());
  // With the second largest change made small, it carries more: it is marked alone.
  rows[38].rt = 1e-6;
  hot.select(rows, 0.5 / double(rows.size()));
  got = std::set<std::uint32_t>(hot.marked().begin(), hot.marked().end());
  EXPECT_EQ(got, (std::set<std::uint32_t>{3, 4, 5}));
  // Every row that changed, with a fraction of 1 (or more, clamped).
  hot.select(rows, 2.0);
  EXPECT_EQ(hot.marked().size(), rows.size());

  // No change at all marks nothing, whatever the fraction.
  hot.remember(rows);
  hot.select(rows, 1.0);
  EXPECT_TRUE(hot.marked().empty());
}

// Changes spread evenly over the rows: the largest 5 % carry 5 % of the whole, and nothing is
// marked; the same changes with one row's made large enough to carry kHotShare are.
TEST(HotRows, ChangesSpreadOverManyRowsMarkNothing) {
  std::vector<SolverRow> rows;
  for (std::uint32_t i = 0; i < 100; ++i)
    rows.push_back(row(2 * i, 2 * i + 1));
  HotRows hot;
  hot.reset(rows, movable(200));
  hot.remember(rows);
  for (std::size_t k = 0; k < rows.size(); ++k)
    rows[k].rn = 1.0 + 1e-3 * double(k);  // every row changes, by about as much
  hot.select(rows, 0.05);
  EXPECT_TRUE(hot.marked().empty());
  // Row 50's weighed change (1e8) outweighs the others' together (about 110) a million times:
  // it and the 4 next largest carry more than kHotShare.
  rows[50].rn = 1e4;
  hot.select(rows, 0.05);
  EXPECT_EQ(hot.marked().size(), 5u);
  EXPECT_TRUE(std::find(hot.marked().begin(), hot.marked().end(), 50u) != hot.marked().end());
}

// The maps that select: none before kHotStart, then every kHotRefresh-th.
TEST(HotRows, SelectionsStartAtTheirFirstMapAndRepeatAtTheirInterval) {
  using nlgs_detail::kHotRefresh;
  using nlgs_detail::kHotStart;
  using nlgs_detail::selects;
  ASSERT_GT(kHotStart, 0);
  for (int m = 0; m < kHotStart; ++m)
    EXPECT_FALSE(selects(m)) << m;
  EXPECT_TRUE(selects(kHotStart));
  EXPECT_FALSE(selects(kHotStart + 1));
  EXPECT_FALSE(selects(kHotStart + kHotRefresh - 1));
  EXPECT_TRUE(selects(kHotStart + kHotRefresh));
  EXPECT_TRUE(selects(kHotStart + 7 * kHotRefresh));
}

// Which bodies pass a mark on: one that can move with up to kWallRows rows, not one with more,
// nor one that cannot move at all (a fixed wall).
TEST(HotRows, AFixedBodyOrOneWithMoreThanAWallsRowsPassesNoMarkOn) {
  const std::uint32_t k = nlgs_detail::kWallRows;
  // Body 0 under k rows (to bodies 3..k+2), body 1 under k + 1 rows, body 2 fixed under 2 rows.
  std::vector<SolverRow> rows;
  for (std::uint32_t i = 0; i < k; ++i)
    rows.push_back(row(0, 3 + i));
  for (std::uint32_t i = 0; i <= k; ++i)
    rows.push_back(row(1, 3 + k + i));
  const std::size_t fixed_first = rows.size();
  rows.push_back(row(2, 3 + 2 * k + 1));
  rows.push_back(row(2, 3 + 2 * k + 2));
  std::vector<SolverBody> bodies = movable(3 + 2 * k + 3);
  bodies[2].imx = bodies[2].imy = bodies[2].ii = 0.0;
  HotRows hot;
  hot.reset(rows, bodies);
  const auto marked_after_change_of = [&](std::size_t r) {
    hot.remember(rows);
    rows[r].rn += 1.0;
    hot.select(rows, 0.5 / double(rows.size()));
    return hot.marked().size();
  };
  EXPECT_EQ(marked_after_change_of(0), std::size_t(k));  // body 0's k rows, through body 0
  EXPECT_EQ(marked_after_change_of(k), 1u);              // body 1 has k + 1 rows: itself only
  EXPECT_EQ(marked_after_change_of(fixed_first), 1u);    // body 2 cannot move: itself only
}

TEST(HotRows, TheSweepsVisitOnlyTheMarkedRowsAndCountTheirVisits) {
  // Two separate pairs of bodies; one disk-like body pressed down on a fixed one in each.
  std::vector<SolverBody> bodies(4);
  for (SolverBody& b : bodies)
    b = {0.0, -1.0, 0.0, 1.0, 1.0, 1.0};
  bodies[0].imx = bodies[0].imy = bodies[0].ii = 0.0;
  bodies[2].imx = bodies[2].imy = bodies[2].ii = 0.0;
  bodies[0].vy = bodies[2].vy = 0.0;
  std::vector<SolverRow> rows{row(0, 1), row(2, 3)};
  for (SolverRow& r : rows)
    assemble_delassus(bodies, r);
  HotRows hot;
  hot.reset(rows, bodies);
  hot.remember(rows);
  rows[0].rt = 1e-3;  // a change on row 0 only
  hot.select(rows, 0.5);
  ASSERT_EQ(hot.marked().size(), 1u);
  rows[0].rt = 0.0;
  EXPECT_EQ(hot.sweep(bodies.data(), rows.data(), 1.0), 2u * nlgs_detail::kHotSweeps);
  // Row 0 is solved (body 1 stops), row 1 untouched (body 3 still falls).
  EXPECT_NEAR(bodies[1].vy, 0.0, 1e-15);
  EXPECT_NEAR(rows[0].rn, 1.0, 1e-12);
  EXPECT_EQ(bodies[3].vy, -1.0);
  EXPECT_EQ(rows[1].rn, 0.0);
}

const std::string& settled() {
  static const std::string bytes = testing::settled_packing(7, 1500);
  return bytes;
}

World load(double hot, double tolerance, int cap = 100000,
           ContactSolver solver = ContactSolver::Anderson) {
  return testing::load_settled(settled(), solver, tolerance, cap, hot);
}

TEST(HotRows, OneStepMatchesATightReferenceAsCloselyAsNlgs) {
  World reference = load(0.0, 1e-9, 1000000, ContactSolver::Nlgs);
  ASSERT_TRUE(reference.step().converged);
  std::vector<ContactRecord> ref, nlgs_forces, hot_forces;
  reference.contact_records(ref);
  ASSERT_GT(ref.size(), 300u);
  World nlgs = load(0.0, 1.666e-4, 100000, ContactSolver::Nlgs);
  World hot = load(0.2, 1.666e-4);
  const StepReport rn = nlgs.step();
  const StepReport rh = hot.step();
  ASSERT_TRUE(rn.converged);
  ASSERT_TRUE(rh.converged);
  EXPECT_LT(rh.residual, 1.666e-4);
  nlgs.contact_records(nlgs_forces);
  hot.contact_records(hot_forces);
  const double en = testing::force_error(nlgs_forces, ref);
  const double eh = testing::force_error(hot_forces, ref);
  std::printf("passes: nlgs %d, hot rows %d; force error: nlgs %.3g, hot rows %.3g\n",
              rn.iterations, rh.iterations, en, eh);
  EXPECT_LT(eh, 2.0 * en + 1e-3);
  for (const ContactRecord& c : hot_forces) {
    EXPECT_GE(c.fn, 0.0);
    EXPECT_LE(std::abs(c.ft), 0.4 * c.fn * (1.0 + 1e-12) + 1e-15);
  }
  // Tight, it reaches the reference's motion (the velocities are unique; the forces of a
  // hyperstatic network are not).
  World tight = load(0.2, 1e-9, 1000000);
  ASSERT_TRUE(tight.step().converged);
  EXPECT_LT(testing::velocity_error(tight, reference), 1e-6);
}

TEST(HotRows, TheSolveWithThemTakesOtherVisitsAndKeepsTheSweepCap) {
  // Wired in: the same step with and without hot rows takes another count of passes and ends
  // on other impulses.
  World with = load(0.2, 1.666e-4), without = load(0.0, 1.666e-4);
  const StepReport rw = with.step(), ro = without.step();
  EXPECT_NE(rw.iterations, ro.iterations);
  EXPECT_NE(std::memcmp(with.bodies().velocity.data(), without.bodies().velocity.data(),
                        sizeof(Vec2) * with.bodies().size()),
            0);
  // A step that cannot converge stops exactly at the cap, whatever the map's passes: caps
  // before the first selection (2 kHotStart passes) and after it, where the hot sweeps run
  // (the impulses then differ from those of the same cap without them; before it they differ
  // too, by the last passes under the cap, plain sweeps for the map's larger bound).
  const int first = 2 * nlgs_detail::kHotStart;
  for (const int cap : {13, first - 3, first + 7, first + 23, first + 61, first + 117}) {
    World w = load(0.2, 1e-14, cap), plain = load(0.0, 1e-14, cap);
    const StepReport r = w.step();
    EXPECT_FALSE(r.converged) << cap;
    EXPECT_EQ(r.iterations, cap);
    plain.step();
    const bool same = std::memcmp(w.bodies().velocity.data(), plain.bodies().velocity.data(),
                                  sizeof(Vec2) * w.bodies().size()) == 0;
    if (cap > first + 2 * nlgs_detail::kHotRefresh) {
      EXPECT_FALSE(same) << cap;
    }
  }
}

TEST(HotRows, ManyStepsConvergeDeterministicallyAndSnapshotsKeepTheFraction) {
  World a = load(0.2, 1.666e-4, 10000);
  World b = load(0.2, 1.666e-4, 10000);
  const std::int64_t capped_before = a.stats().steps_not_converged;
  for (int k = 0; k < 30; ++k) {
    EXPECT_TRUE(a.step().converged) << "step " << k;
    b.step();
  }
  EXPECT_EQ(a.stats().steps_not_converged, capped_before);
  const BodyTable& ba = a.bodies();
  const BodyTable& bb = b.bodies();
  EXPECT_EQ(std::memcmp(ba.velocity.data(), bb.velocity.data(), sizeof(Vec2) * ba.size()), 0);
  EXPECT_EQ(std::memcmp(ba.position.data(), bb.position.data(), sizeof(Vec2) * ba.size()), 0);
  std::ostringstream out;
  a.save(out);
  std::istringstream in(out.str());
  World c = World::load(in);
  EXPECT_EQ(c.settings().hot_row_fraction, 0.2);
  // A snapshot written before the fraction existed loads without hot rows.
  const std::string path =
      std::string(GRANULAR_SOURCE_DIR) + "/tests/engine/data/anderson_cycle.snapshot";
  std::ifstream old(path, std::ios::binary);
  ASSERT_TRUE(old) << path;
  EXPECT_EQ(World::load(old).settings().hot_row_fraction, 0.0);
  // The loaded world takes the step the saved one takes.
  const StepReport ra = a.step(), rc = c.step();
  EXPECT_EQ(ra.iterations, rc.iterations);
  EXPECT_EQ(std::memcmp(a.bodies().velocity.data(), c.bodies().velocity.data(),
                        sizeof(Vec2) * a.bodies().size()),
            0);
}

// On several threads each thread marks and sweeps its own strip's rows (nlgs_partitioned.hpp):
// the same checks as on one thread, for two and three threads.
TEST(HotRows, OnSeveralThreadsTheSolveIsWiredConvergesToTheReferenceAndKeepsTheCap) {
  World reference = load(0.0, 1e-9, 1000000, ContactSolver::Nlgs);
  ASSERT_TRUE(reference.step().converged);
  for (const int threads : {2, 3}) {
    World with = load(0.2, 1.666e-4), without = load(0.0, 1.666e-4);
    with.set_threads(threads);
    without.set_threads(threads);
    const StepReport rw = with.step(), ro = without.step();
    ASSERT_TRUE(rw.converged) << threads;
    EXPECT_LT(rw.residual, 1.666e-4);
    EXPECT_NE(rw.iterations, ro.iterations) << threads;
    EXPECT_NE(std::memcmp(with.bodies().velocity.data(), without.bodies().velocity.data(),
                          sizeof(Vec2) * with.bodies().size()),
              0);
    World tight = load(0.2, 1e-9, 1000000);
    tight.set_threads(threads);
    ASSERT_TRUE(tight.step().converged) << threads;
    EXPECT_LT(testing::velocity_error(tight, reference), 1e-6) << threads;
    const int first = 2 * nlgs_detail::kHotStart;
    for (const int cap : {13, first + 7, first + 23, first + 61, first + 117}) {
      World w = load(0.2, 1e-14, cap);
      w.set_threads(threads);
      const StepReport r = w.step();
      EXPECT_FALSE(r.converged) << threads << " threads, cap " << cap;
      EXPECT_EQ(r.iterations, cap) << threads << " threads";
    }
  }
  // Deterministic for a given thread count.
  World a = load(0.2, 1.666e-4, 10000), b = load(0.2, 1.666e-4, 10000);
  a.set_threads(2);
  b.set_threads(2);
  for (int k = 0; k < 30; ++k) {
    EXPECT_TRUE(a.step().converged) << "step " << k;
    b.step();
  }
  EXPECT_EQ(std::memcmp(a.bodies().velocity.data(), b.bodies().velocity.data(),
                        sizeof(Vec2) * a.bodies().size()),
            0);
  EXPECT_EQ(std::memcmp(a.bodies().position.data(), b.bodies().position.data(),
                        sizeof(Vec2) * a.bodies().size()),
            0);
}

// With hot rows the serial accelerated solve sweeps unblocked whatever the block size: the same
// step, bit for bit, with blocks of 100 rows and without.
TEST(HotRows, TheSolveWithThemIgnoresTheBlockSize) {
  World blocked = load(0.2, 1.666e-4), unblocked = load(0.2, 1.666e-4);
  Settings s = blocked.settings();
  ASSERT_EQ(s.solver, ContactSolver::Anderson);
  s.sweep_block_rows = 100;
  blocked.set_settings(s);
  s.sweep_block_rows = 0;
  unblocked.set_settings(s);
  const StepReport rb = blocked.step(), ru = unblocked.step();
  ASSERT_GT(ru.contacts, 2 * 100);  // several blocks' worth
  EXPECT_EQ(rb.iterations, ru.iterations);
  EXPECT_EQ(std::memcmp(blocked.bodies().velocity.data(), unblocked.bodies().velocity.data(),
                        sizeof(Vec2) * blocked.bodies().size()),
            0);
  // Without them the block size matters (the schedule is on).
  World b0 = load(0.0, 1.666e-4), u0 = load(0.0, 1.666e-4);
  Settings t = b0.settings();
  t.sweep_block_rows = 100;
  b0.set_settings(t);
  t.sweep_block_rows = 0;
  u0.set_settings(t);
  b0.step();
  u0.step();
  EXPECT_NE(std::memcmp(b0.bodies().velocity.data(), u0.bodies().velocity.data(),
                        sizeof(Vec2) * b0.bodies().size()),
            0);
}

TEST(HotRows, SettingsRefuseAFractionOutsideZeroToOne) {
  Settings s;
  EXPECT_EQ(s.hot_row_fraction, 0.0);  // off unless asked for
  for (const double bad : {-0.1, 1.5, std::numeric_limits<double>::quiet_NaN()}) {
    s.hot_row_fraction = bad;
    try {
      s.validate();
      ADD_FAILURE() << "accepted " << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("hot_row_fraction"), std::string::npos) << e.what();
    }
  }
  s.hot_row_fraction = 0.0;
  EXPECT_NO_THROW(s.validate());
  s.hot_row_fraction = 1.0;
  EXPECT_NO_THROW(s.validate());
}

}  // namespace
}  // namespace granular
