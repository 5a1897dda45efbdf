// The partitioned NLGS (nlgs_partitioned.hpp) and its thread team: the barrier separates
// phases, the partition covers every contact once and balances the strips, fixed bodies are
// shared safely, the solution matches the serial sweep within the tolerance, and a run on a
// given thread count is deterministic.
#include "engine/nlgs_partitioned.hpp"
#include "tests/support/world_motion.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/box_scene.hpp"
#include "engine/thread_team.hpp"

namespace granular {
namespace {

TEST(ThreadTeam, BarrierSeparatesWritesFromTheReadsThatFollow) {
  for (const int size : {2, 3, 4}) {
    ThreadTeam team(size);
    std::vector<std::atomic<int>> slot(static_cast<std::size_t>(size));
    std::atomic<int> mismatches{0};
    team.run([&](int t) {
      for (int round = 1; round <= 2000; ++round) {
        slot[static_cast<std::size_t>(t)].store(round, std::memory_order_relaxed);
        team.barrier();
        for (int m = 0; m < size; ++m)
          if (slot[static_cast<std::size_t>(m)].load(std::memory_order_relaxed) != round)
            mismatches.fetch_add(1);
        team.barrier();
      }
    });
    EXPECT_EQ(mismatches.load(), 0) << size << " threads";
  }
}

TEST(ThreadTeam, RunsEveryMemberOnceAndRethrowsAMembersException) {
  ThreadTeam team(3);
  std::atomic<int> mask{0};
  team.run([&](int t) { mask.fetch_or(1 << t); });
  EXPECT_EQ(mask.load(), 0b111);
  EXPECT_THROW(team.run([](int t) {
    if (t == 2) throw std::runtime_error("member 2");
  }),
               std::runtime_error);
  // The team is still usable afterwards.
  mask = 0;
  team.run([&](int t) { mask.fetch_or(1 << t); });
  EXPECT_EQ(mask.load(), 0b111);
  EXPECT_THROW(ThreadTeam(0), std::invalid_argument);
  EXPECT_THROW(PartitionedNlgs(1), std::invalid_argument);
}

// n unit disks in a line along x (non-periodic), each falling at speed 1 onto one fixed floor
// body shared by all of them, touching their neighbours with no relative velocity. The exact
// solution: each floor contact takes the impulse 1, the neighbour contacts none.
TEST(PartitionedNlgs, SharedFixedFloorWithoutPeriodGivesTheExactImpulses) {
  const int n = 41;
  std::vector<SolverBody> bodies(1 + n);
  bodies[0] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};  // the floor: no free axis
  std::vector<double> body_x(1 + n, 0.0);
  std::vector<std::uint8_t> kind(1 + n, 0);
  for (int i = 1; i <= n; ++i) {
    bodies[std::size_t(i)] = {0.0, -1.0, 0.0, 1.0, 1.0, 8.0};
    body_x[std::size_t(i)] = double(i);
  }
  std::vector<SolverRow> rows;
  std::vector<double> row_x;
  auto row = [&](std::uint32_t a, std::uint32_t b, double nx, double ny, double x) {
    SolverRow r{};
    r.ba = a;
    r.bb = b;
    r.nx = nx;
    r.ny = ny;
    r.mu = 0.5;
    rows.push_back(r);
    row_x.push_back(x);
  };
  for (int i = 1; i <= n; ++i) {
    row(0, std::uint32_t(i), 0.0, 1.0, double(i));  // floor under disk i, normal up
    if (i < n) row(std::uint32_t(i), std::uint32_t(i + 1), 1.0, 0.0, i + 0.5);
  }
  for (SolverRow& r : rows)
    assemble_delassus(bodies, r);
  Settings s;
  s.tolerance = 1e-10;
  s.max_iterations = 200;
  PartitionedNlgs solver(2);
  const NlgsResult res = solver.solve(bodies, rows, body_x, kind, row_x, 0.0, 0.0, s);
  EXPECT_TRUE(res.converged);
  const PartitionStats& p = solver.last_partition();
  EXPECT_GT(p.strip_rows[0], 30);
  EXPECT_GT(p.strip_rows[1], 30);
  EXPECT_EQ(p.interface_rows[0], 1);  // the neighbour contact across the middle
  EXPECT_EQ(p.interface_rows[1], 0);  // no period, no seam
  EXPECT_EQ(p.rest_rows, 0);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const double expected = rows[k].ba == 0 ? 1.0 : 0.0;
    EXPECT_NEAR(rows[k].rn, expected, 1e-12) << "row " << k;
    EXPECT_NEAR(rows[k].rt, 0.0, 1e-12) << "row " << k;
  }
  for (int i = 1; i <= n; ++i)
    EXPECT_NEAR(bodies[std::size_t(i)].vy, 0.0, 1e-12) << "disk " << i;
  EXPECT_EQ(bodies[0].vx, 0.0);
  EXPECT_EQ(bodies[0].vy, 0.0);
  EXPECT_THROW(solver.solve(bodies, rows, std::vector<double>(3), kind, row_x, 0.0, 0.0, s),
               std::invalid_argument);
  std::vector<std::uint8_t> bad_kind = kind;
  bad_kind[1] = kBodyFixed;  // fixed bodies are found from their masses, not told
  EXPECT_THROW(solver.solve(bodies, rows, body_x, bad_kind, row_x, 0.0, 0.0, s),
               std::invalid_argument);
}

// A dense, elongated packing between a fixed floor and a top wall free in y, periodic in x.
BoxScene build_settled_scene() {
  Settings s;
  s.time_step = 2e-3;
  s.tolerance = 1.666e-4;
  s.gravity = Vec2(0.0, -1.0);  // the rows of grains fall into a packing at once
  BoxSceneOptions o;
  o.grains = 300;
  o.aspect = 3.0;
  o.lambda_max = 3.0;
  o.wall_mass_ratio = 0.05;
  o.seed = 5;
  BoxScene scene = build_box_scene(o, s);
  for (int k = 0; k < 1500; ++k)
    scene.world.step();
  return scene;
}

std::string motion(const World& w) {
  return testing::motion_bytes(w);
}

std::string snapshot(const World& w) {
  std::ostringstream out;
  w.save(out);
  return out.str();
}

// Built once for the tests below (settling takes seconds).
const std::string& settled_snapshot() {
  static const std::string bytes = snapshot(build_settled_scene().world);
  return bytes;
}

World load(const std::string& bytes) {
  std::istringstream in(bytes);
  return World::load(in);
}

TEST(PartitionedNlgs, OneStepMatchesTheSerialSweepWithinTheTolerance) {
  const std::string& start = settled_snapshot();
  Settings tight = load(start).settings();
  tight.tolerance = 1e-8;
  tight.max_iterations = 200000;
  World serial = load(start), split = load(start);
  serial.set_settings(tight);
  split.set_settings(tight);
  split.set_threads(2);
  ASSERT_EQ(split.threads(), 2);
  const StepReport a = serial.step(), b = split.step();
  ASSERT_TRUE(a.converged);
  ASSERT_TRUE(b.converged);
  // The partition puts every contact in one group, both strips hold a fair share, and the top
  // wall's contacts (a body spanning the box) wait for the serial group.
  const PartitionStats* p = split.last_partition();
  ASSERT_NE(p, nullptr);
  const int total = p->strip_rows[0] + p->strip_rows[1] + p->interface_rows[0] +
                    p->interface_rows[1] + p->rest_rows;
  EXPECT_EQ(total, b.contacts);
  std::printf("strips %d %d, interfaces %d %d, rest %d; sweeps %d serial, %d split\n",
              p->strip_rows[0], p->strip_rows[1], p->interface_rows[0], p->interface_rows[1],
              p->rest_rows, a.iterations, b.iterations);
  EXPECT_GT(p->rest_rows, 0);
  EXPECT_GT(p->interface_rows[0], 0);
  EXPECT_GT(p->interface_rows[1], 0);
  EXPECT_NEAR(double(p->strip_rows[0]) / p->strip_rows[1], 1.0, 0.35);
  EXPECT_LT(double(p->rest_rows) / total, 0.15);
  // Same contacts; the same velocities to well within the size of a grain's motion in a step.
  ASSERT_EQ(a.contacts, b.contacts);
  double vmax = 0.0, dv = 0.0;
  for (BodyId k = 0; k < serial.bodies().size(); ++k) {
    vmax = std::max(vmax, serial.bodies().velocity[k].norm());
    dv = std::max(dv, (serial.bodies().velocity[k] - split.bodies().velocity[k]).norm());
  }
  EXPECT_LT(dv, 1e-3 * vmax + 1e-9) << "largest velocity " << vmax;
  // Convergence is kept: the split sweep needs about as many sweeps as the serial one.
  EXPECT_LT(b.iterations, 1.5 * a.iterations + 20) << a.iterations;
}

TEST(PartitionedNlgs, ARunOnTwoThreadsIsDeterministicAndSnapshotsOmitTheThreadCount) {
  const std::string& start = settled_snapshot();
  auto run = [&](int threads) {
    World w = load(start);
    w.set_threads(threads);
    long iterations = 0;
    for (int k = 0; k < 60; ++k)
      iterations += w.step().iterations;
    return std::pair{motion(w), iterations};
  };
  const auto first = run(2), second = run(2), serial = run(1);
  EXPECT_TRUE(first.first == second.first);  // bit for bit
  EXPECT_EQ(first.second, second.second);
  EXPECT_FALSE(first.first ==
               serial.first);  // another visiting order: a (slightly) different state
  World w = load(start);
  w.set_threads(2);
  EXPECT_EQ(load(snapshot(w)).threads(), 1);
  EXPECT_THROW(w.set_threads(0), std::invalid_argument);
  EXPECT_THROW(w.set_threads(65), std::invalid_argument);
  w.set_threads(4);
  EXPECT_EQ(w.threads(), 4);
  EXPECT_TRUE(w.step().converged);
  w.set_threads(1);
  EXPECT_EQ(w.last_partition(), nullptr);
}

}  // namespace
}  // namespace granular
