// The Anderson-accelerated NLGS (engine/nlgs_anderson.hpp) solves the problem NLGS solves: the
// same convergence check, forces as close to a tight reference as NLGS's own, in fewer sweeps,
// deterministically.
#include "engine/nlgs_anderson.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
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
  static const std::string bytes = testing::settled_packing(7, 1500);
  return bytes;
}

World load(ContactSolver solver, double tolerance, int cap = 100000) {
  return testing::load_settled(settled(), solver, tolerance, cap);
}

using testing::force_error;
using testing::velocity_error;

TEST(NlgsAnderson, OneStepMatchesATightReferenceAsCloselyAsNlgs) {
  World reference = load(ContactSolver::Nlgs, 1e-9, 1000000);
  const StepReport r = reference.step();
  ASSERT_TRUE(r.converged);
  std::vector<ContactRecord> ref, nlgs_forces, anderson_forces;
  reference.contact_records(ref);
  ASSERT_GT(ref.size(), 300u);

  World nlgs = load(ContactSolver::Nlgs, 1.666e-4);
  World anderson = load(ContactSolver::Anderson, 1.666e-4);
  const StepReport rn = nlgs.step();
  const StepReport ra = anderson.step();
  ASSERT_TRUE(rn.converged);
  ASSERT_TRUE(ra.converged);
  EXPECT_LT(ra.residual, 1.666e-4);  // the same check, passed
  nlgs.contact_records(nlgs_forces);
  anderson.contact_records(anderson_forces);
  const double en = force_error(nlgs_forces, ref), ea = force_error(anderson_forces, ref);
  std::printf("sweeps: reference %d, nlgs %d, anderson %d; force error: nlgs %.3g, anderson %.3g\n",
              r.iterations, rn.iterations, ra.iterations, en, ea);
  EXPECT_LT(ea, 2.0 * en + 1e-3);
  EXPECT_LT(ra.iterations, rn.iterations);
  // Every force admissible: fn >= 0 and |ft| <= mu fn.
  for (const ContactRecord& c : anderson_forces) {
    EXPECT_GE(c.fn, 0.0);
    EXPECT_LE(std::abs(c.ft), 0.4 * c.fn * (1.0 + 1e-12) + 1e-15);
  }
  // At a tight tolerance the two methods reach the same motion. The forces of rigid grains in
  // a hyperstatic network are not unique (the velocities are): converged to 1e-9, the two
  // agree on the velocities to about 2e-8 and on the forces to about 1e-3 (0.9e-3 and 1.4e-3
  // measured without and with the stall fallback of nlgs_anderson.cpp).
  World tight = load(ContactSolver::Anderson, 1e-9, 1000000);
  ASSERT_TRUE(tight.step().converged);
  std::vector<ContactRecord> tight_forces;
  tight.contact_records(tight_forces);
  EXPECT_LT(force_error(tight_forces, ref), 5e-3);
  EXPECT_LT(velocity_error(tight, reference), 1e-6);
}

TEST(NlgsAnderson, ManyStepsStayConvergedWithFewerSweeps) {
  World nlgs = load(ContactSolver::Nlgs, 1.666e-4, 10000);
  World anderson = load(ContactSolver::Anderson, 1.666e-4, 10000);
  std::int64_t sweeps_nlgs = 0, sweeps_anderson = 0;
  const std::int64_t capped_before = anderson.stats().steps_not_converged;  // from the settling
  for (int k = 0; k < 30; ++k) {
    sweeps_nlgs += nlgs.step().iterations;
    const StepReport r = anderson.step();
    EXPECT_TRUE(r.converged) << "step " << k;
    sweeps_anderson += r.iterations;
  }
  std::printf("30 steps: nlgs %lld sweeps, anderson %lld\n", (long long)sweeps_nlgs,
              (long long)sweeps_anderson);
  EXPECT_LT(sweeps_anderson, sweeps_nlgs);
  EXPECT_EQ(anderson.stats().steps_not_converged, capped_before);
}

TEST(NlgsAnderson, DeterministicAndKeptBySnapshots) {
  World a = load(ContactSolver::Anderson, 1.666e-4);
  World b = load(ContactSolver::Anderson, 1.666e-4);
  for (int k = 0; k < 5; ++k) {
    a.step();
    b.step();
  }
  const BodyTable& ba = a.bodies();
  const BodyTable& bb = b.bodies();
  EXPECT_EQ(std::memcmp(ba.velocity.data(), bb.velocity.data(), sizeof(Vec2) * ba.size()), 0);
  EXPECT_EQ(std::memcmp(ba.position.data(), bb.position.data(), sizeof(Vec2) * ba.size()), 0);
  // The solver and its memory travel with the world.
  Settings s = a.settings();
  s.anderson_memory = 7;
  a.set_settings(s);
  std::ostringstream out;
  a.save(out);
  std::istringstream in(out.str());
  const World c = World::load(in);
  EXPECT_EQ(c.settings().solver, ContactSolver::Anderson);
  EXPECT_EQ(c.settings().anderson_memory, 7);
}

TEST(NlgsAnderson, SettingsRefuseAMemoryOutOfRange) {
  Settings s;
  s.anderson_memory = 0;
  EXPECT_THROW(s.validate(), std::invalid_argument);
  s.anderson_memory = 51;
  EXPECT_THROW(s.validate(), std::invalid_argument);
  s.anderson_memory = 1;
  EXPECT_NO_THROW(s.validate());
  EXPECT_STREQ(to_string(ContactSolver::Anderson), "anderson");
  EXPECT_STREQ(to_string(ContactSolver::Nlgs), "nlgs");
}

// One disk resting on the floor under gravity: the exact impulse is m g dt, whichever solver.
TEST(NlgsAnderson, SingleRestingContactIsExact) {
  for (const ContactSolver solver : {ContactSolver::Nlgs, ContactSolver::Anderson}) {
    Settings s;
    s.solver = solver;
    s.gravity = Vec2(0.0, -1.0);
    s.time_step = 1e-3;
    World w(s);
    w.add_wall(0.0, +1, 1.0);
    const BodyId disk = w.add_grain(Vec2(0.0, 0.5), 0.0, 1.0, 1.0);
    const double mass = w.bodies().mass[disk];
    for (int k = 0; k < 10; ++k)
      w.step();
    std::vector<ContactRecord> c;
    w.contact_records(c);
    ASSERT_EQ(c.size(), 1u) << to_string(solver);
    EXPECT_NEAR(std::abs(c[0].fn), mass, 1e-9 * mass) << to_string(solver);  // force m g
  }
}

}  // namespace
}  // namespace granular

namespace granular {
namespace {

// An odd cap is never exceeded, although the accelerated iteration takes sweeps in pairs.
TEST(NlgsAnderson, AnOddSweepCapIsKept) {
  std::istringstream in(settled());
  World w = World::load(in);
  Settings s = w.settings();
  s.solver = ContactSolver::Anderson;
  s.tolerance = 1e-12;
  s.max_iterations = 5;
  w.set_settings(s);
  for (int k = 0; k < 3; ++k) {
    const StepReport r = w.step();
    EXPECT_FALSE(r.converged);
    EXPECT_EQ(r.iterations, 5);
  }
}

}  // namespace
}  // namespace granular

namespace granular {
namespace {

// A step the accelerated iteration once cycled on (80 sweeps a period, residual 1 600 to 29 000
// times the tolerance, to the cap of 10 000 sweeps) while plain NLGS converges: the state before
// shear step 6 557 of a 60-grain sample (case A, S 0.5, lambda 1 to 2, I 0.02, seed 1), saved
// as a snapshot. The acceleration must notice the stall and converge.
TEST(NlgsAnderson, AStepItOnceCycledOnConverges) {
  const std::string path =
      std::string(GRANULAR_SOURCE_DIR) + "/tests/engine/data/anderson_cycle.snapshot";
  std::ifstream in(path, std::ios::binary);
  ASSERT_TRUE(in) << path;
  const World saved = World::load(in);
  ASSERT_EQ(saved.settings().max_iterations, 10000);
  for (const ContactSolver solver : {ContactSolver::Nlgs, ContactSolver::Anderson}) {
    World w = saved;
    Settings s = w.settings();
    s.solver = solver;
    w.set_settings(s);
    const StepReport r = w.step();
    EXPECT_TRUE(r.converged) << to_string(solver) << ": " << r.iterations << " sweeps, residual "
                             << r.residual;
    EXPECT_LT(r.iterations, 10000) << to_string(solver);
    std::printf("%s: %d sweeps, residual %.3g\n", to_string(solver), r.iterations, r.residual);
  }
}

}  // namespace
}  // namespace granular

namespace granular {
namespace {

// The same iteration on two threads, over the partitioned sweep (engine/nlgs_partitioned.hpp):
// it passes the same check, with forces as close to a tight reference as NLGS's, in fewer
// sweeps, and reaches the same motion when converged tightly.
TEST(NlgsAnderson, OnTwoThreadsItSolvesTheSameProblem) {
  World reference = load(ContactSolver::Anderson, 1e-9, 1000000);
  ASSERT_TRUE(reference.step().converged);
  std::vector<ContactRecord> ref, nlgs_forces, split_forces;
  reference.contact_records(ref);

  World nlgs = load(ContactSolver::Nlgs, 1.666e-4);
  const StepReport rn = nlgs.step();
  ASSERT_TRUE(rn.converged);
  nlgs.contact_records(nlgs_forces);

  World split = load(ContactSolver::Anderson, 1.666e-4);
  split.set_threads(2);
  const StepReport rs = split.step();
  ASSERT_NE(split.last_partition(), nullptr);
  const PartitionStats& p = *split.last_partition();
  // Both strips and the interfaces hold contacts: the split is really used.
  ASSERT_EQ(p.strip_rows.size(), 2u);
  EXPECT_GT(p.strip_rows[0], 100);
  EXPECT_GT(p.strip_rows[1], 100);
  EXPECT_GT(p.interface_rows[0] + p.interface_rows[1], 0);
  ASSERT_TRUE(rs.converged);
  EXPECT_LT(rs.residual, 1.666e-4);
  split.contact_records(split_forces);
  const double en = force_error(nlgs_forces, ref), es = force_error(split_forces, ref);
  std::printf("sweeps: nlgs %d, anderson on 2 threads %d; force error: nlgs %.3g, anderson %.3g\n",
              rn.iterations, rs.iterations, en, es);
  EXPECT_LT(es, 2.0 * en + 1e-3);
  EXPECT_LT(rs.iterations, rn.iterations);
  for (const ContactRecord& c : split_forces) {
    EXPECT_GE(c.fn, 0.0);
    EXPECT_LE(std::abs(c.ft), 0.4 * c.fn * (1.0 + 1e-12) + 1e-15);
  }

  World tight = load(ContactSolver::Anderson, 1e-9, 1000000);
  tight.set_threads(2);
  ASSERT_TRUE(tight.step().converged);
  EXPECT_LT(velocity_error(tight, reference), 1e-6);
}

// For a given thread count a run is deterministic, and the stall guard works on the partition
// too (the step the serial iteration once cycled on).
TEST(NlgsAnderson, OnTwoThreadsItIsDeterministicAndConvergesWhereItOnceCycled) {
  auto run = [] {
    World w = load(ContactSolver::Anderson, 1.666e-4, 10000);
    w.set_threads(2);
    std::int64_t sweeps = 0;
    for (int k = 0; k < 10; ++k) {
      const StepReport r = w.step();
      EXPECT_TRUE(r.converged) << "step " << k;
      sweeps += r.iterations;
    }
    return std::make_pair(testing::motion_bytes(w), sweeps);
  };
  const auto first = run(), second = run();
  EXPECT_EQ(first.second, second.second);
  EXPECT_TRUE(first.first == second.first) << "two runs on two threads differ";

  const std::string path =
      std::string(GRANULAR_SOURCE_DIR) + "/tests/engine/data/anderson_cycle.snapshot";
  std::ifstream in(path, std::ios::binary);
  ASSERT_TRUE(in) << path;
  World w = World::load(in);
  ASSERT_EQ(w.settings().solver, ContactSolver::Anderson);
  w.set_threads(2);
  const StepReport r = w.step();
  EXPECT_TRUE(r.converged) << r.iterations << " sweeps, residual " << r.residual;
  std::printf("cycle step on 2 threads: %d sweeps, residual %.3g\n", r.iterations, r.residual);
}

}  // namespace
}  // namespace granular
