// The blocked schedule of the serial sweeps (engine/nlgs.hpp, Settings::sweep_block_rows) solves
// the problem the unblocked sweeps solve: the same check passed, forces nearly as close to a
// tight reference (within 3 times the unblocked error, over four tolerances), the same motion when
// converged tightly, deterministically, with the sweep cap counted in row passes; a solve no larger
// than a block, and the partitioned solve on two threads, are swept exactly as without blocks. The
// scene is small (about 600 contacts), with blocks of 150 rows, so the blocks are really used.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/box_scene.hpp"
#include "engine/world.hpp"
#include "tests/support/settled_packing.hpp"
#include "tests/support/world_motion.hpp"

namespace granular {
namespace {

// The solvers' settled packing (tests/support/settled_packing.hpp), built once.
const std::string& settled() {
  static const std::string bytes = testing::settled_packing(11, 1200);
  return bytes;
}

struct Solve {
  ContactSolver solver = ContactSolver::Nlgs;
  int block = 0;
  int threads = 1;
  double tolerance = 1.666e-4;
  int cap = 1000000;
};

World load(const Solve& o) {
  std::istringstream in(settled());
  World w = World::load(in);
  Settings s = w.settings();
  s.solver = o.solver;
  s.sweep_block_rows = o.block;
  s.hot_row_fraction = 0.0;  // the accelerated solve with hot rows does not block
  s.tolerance = o.tolerance;
  s.max_iterations = o.cap;
  w.set_settings(s);
  w.set_threads(o.threads);
  return w;
}

using testing::force_error;
using testing::velocity_error;

std::vector<ContactRecord> forces(const World& w) {
  std::vector<ContactRecord> out;
  w.contact_records(out);
  return out;
}

const char* name(const Solve& o) {
  return o.solver == ContactSolver::Nlgs
             ? (o.threads == 1 ? "nlgs, 1 thread" : "nlgs, 2 threads")
             : (o.threads == 1 ? "anderson, 1 thread" : "anderson, 2 threads");
}

// Both solvers on one thread (the blocked schedule), or on one and on two.
std::vector<Solve> every_solve(int block, bool two_threads = false) {
  std::vector<Solve> out;
  for (const ContactSolver solver : {ContactSolver::Nlgs, ContactSolver::Anderson}) {
    out.push_back({solver, block, 1});
    if (two_threads) out.push_back({solver, block, 2});
  }
  return out;
}

// Where an iteration stops within the check's interval decides much of its distance from the
// reference at one tolerance (the forces of a hyperstatic network are not unique), so the
// errors are compared over four tolerances, by the geometric mean of their ratios. The same
// check passed, blocks of a quarter of this scene's rows leave the forces farther from the
// reference than the unblocked sweeps: 1.45 times for NLGS and 2.3 times for Anderson
// (measured with the 128-byte rows of nlgs.hpp). At 10 000 grains with the default blocks the
// Anderson forces were 5.3 % from the reference blocked and 6.0 % unblocked
// (docs/performance.md, "Engine").
TEST(BlockedSweep, OneStepMatchesATightReferenceNearlyAsCloselyAsTheUnblockedSweep) {
  World reference = load({ContactSolver::Anderson, 0, 1, 1e-10});
  ASSERT_TRUE(reference.step().converged);
  const std::vector<ContactRecord> ref = forces(reference);
  ASSERT_GT(ref.size(), 500u);  // blocks of 150 rows: several per solve, and per strip
  for (const Solve& solve : every_solve(150)) {
    double log_ratio = 0.0;
    const std::vector<double> tolerances = {1e-4, 1.666e-4, 3e-4, 6e-4};
    for (const double tolerance : tolerances) {
      Solve blocked = solve;
      blocked.tolerance = tolerance;
      Solve plain = blocked;
      plain.block = 0;
      World a = load(plain), b = load(blocked);
      const StepReport ra = a.step(), rb = b.step();
      ASSERT_TRUE(ra.converged) << name(plain);
      ASSERT_TRUE(rb.converged) << name(blocked);
      EXPECT_LT(rb.residual, tolerance) << name(blocked);  // the same check, passed
      // A blocked sweep is two row passes, and the count is in passes: even for NLGS, whose
      // unblocked count is a multiple of the check interval.
      EXPECT_EQ(rb.iterations % 2, 0) << name(blocked);
      const std::vector<ContactRecord> fa = forces(a), fb = forces(b);
      const double ea = force_error(fa, ref), eb = force_error(fb, ref);
      std::printf("%-20s tol %.3g: sweeps unblocked %5d, blocked %5d; force error %.3g, %.3g\n",
                  name(blocked), tolerance, ra.iterations, rb.iterations, ea, eb);
      ASSERT_GT(ea, 0.0);
      log_ratio += std::log(eb / ea) / static_cast<double>(tolerances.size());
      // The order of the visits differs, so the iterates do.
      EXPECT_GT(force_error(fb, fa), 0.0) << name(blocked) << ": the blocks were not used";
      for (const ContactRecord& c : fb) {
        EXPECT_GE(c.fn, 0.0);
        EXPECT_LE(std::abs(c.ft), 0.4 * c.fn * (1.0 + 1e-12) + 1e-15);
      }
    }
    std::printf("%-20s blocked / unblocked force error, geometric mean %.3g\n", name(solve),
                std::exp(log_ratio));
    EXPECT_LT(std::exp(log_ratio), 3.0) << name(solve);
  }
}

// Converged tightly, the blocked solve reaches the reference's motion (the velocities are
// unique; the forces of a hyperstatic network are not).
TEST(BlockedSweep, ATightToleranceReachesTheSameMotion) {
  World reference = load({ContactSolver::Anderson, 0, 1, 1e-10});
  ASSERT_TRUE(reference.step().converged);
  for (const Solve& blocked :
       {Solve{ContactSolver::Nlgs, 150, 1, 1e-9}, Solve{ContactSolver::Anderson, 150, 1, 1e-9}}) {
    World w = load(blocked);
    ASSERT_TRUE(w.step().converged) << name(blocked);
    EXPECT_LT(velocity_error(w, reference), 1e-6) << name(blocked);
  }
}

TEST(BlockedSweep, RunsAreDeterministicAndStayConverged) {
  for (const Solve& blocked : every_solve(150)) {
    auto run = [&] {
      World w = load({blocked.solver, blocked.block, blocked.threads, 1.666e-4, 10000});
      std::int64_t sweeps = 0;
      for (int k = 0; k < 8; ++k) {
        const StepReport r = w.step();
        EXPECT_TRUE(r.converged) << name(blocked) << ", step " << k;
        sweeps += r.iterations;
      }
      return std::make_pair(testing::motion_bytes(w), sweeps);
    };
    const auto first = run(), second = run();
    EXPECT_EQ(first.second, second.second) << name(blocked);
    EXPECT_TRUE(first.first == second.first) << name(blocked) << ": two runs differ";
  }
}

// A solve with no more rows than a block is swept exactly as without blocks, bit for bit, and so
// is a partitioned one, whatever the block.
TEST(BlockedSweep, ASolveNoLargerThanABlockAndAPartitionedOneAreUnchanged) {
  std::vector<Solve> cases = every_solve(100000);
  for (Solve s : every_solve(150, true))
    if (s.threads == 2) cases.push_back(s);
  for (const Solve& big : cases) {
    Solve plain = big;
    plain.block = 0;
    World a = load(plain), b = load(big);
    for (int k = 0; k < 3; ++k) {
      const StepReport ra = a.step(), rb = b.step();
      EXPECT_EQ(ra.iterations, rb.iterations) << name(big);
    }
    EXPECT_TRUE(testing::motion_bytes(a) == testing::motion_bytes(b)) << name(big);
  }
}

// The cap counts row passes and is never exceeded, odd or even, by either solver.
TEST(BlockedSweep, TheSweepCapIsKeptInRowPasses) {
  for (const int cap : {1, 2, 3, 5, 7, 12}) {
    for (Solve blocked : every_solve(150, true)) {
      blocked.tolerance = 1e-14;
      blocked.cap = cap;
      World w = load(blocked);
      const StepReport r = w.step();
      EXPECT_FALSE(r.converged) << name(blocked) << ", cap " << cap;
      EXPECT_EQ(r.iterations, cap) << name(blocked) << ", cap " << cap;
    }
  }
}

TEST(BlockedSweep, TheBlockSizeTravelsWithSnapshotsAndIsValidated) {
  World w = load({ContactSolver::Anderson, 150, 1});
  std::ostringstream out;
  w.save(out);
  std::istringstream in(out.str());
  EXPECT_EQ(World::load(in).settings().sweep_block_rows, 150);
  // A snapshot written before the schedule existed goes on unblocked, as it began.
  const std::string path =
      std::string(GRANULAR_SOURCE_DIR) + "/tests/engine/data/anderson_cycle.snapshot";
  std::ifstream old(path, std::ios::binary);
  ASSERT_TRUE(old) << path;
  EXPECT_EQ(World::load(old).settings().sweep_block_rows, 0);

  Settings s;
  EXPECT_GT(s.sweep_block_rows, 0);  // new runs sweep in blocks
  s.sweep_block_rows = -1;
  try {
    s.validate();
    ADD_FAILURE() << "a negative block size was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sweep_block_rows"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("-1"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace granular
