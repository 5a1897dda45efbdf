// Statics of a vertical column of touching disks pressed between a fixed bottom wall and a top
// wall free in y: every contact carries exactly what lies above it (applied force, weights).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "engine/world.hpp"

namespace granular {
namespace {

constexpr int kDisks = 6;
constexpr double kForce = 2.5;      // applied on the top wall, downwards
constexpr double kWallMass = 0.75;  // top wall

struct Column {
  World world;
  BodyId bottom, top;
  std::vector<BodyId> disks;
};

Column make_column(const Settings& s) {
  Column c{World(s), 0, 0, {}};
  c.bottom = c.world.add_wall(0.0, +1, 1.0);
  for (int i = 0; i < kDisks; ++i)
    c.disks.push_back(c.world.add_grain(Vec2(0.0, 0.5 + i), 0.0, 1.0, 1.0));
  c.top = c.world.add_wall(static_cast<double>(kDisks), -1, kWallMass);
  c.world.set_dof(c.top, kY, DofMode::Free);
  c.world.set_force(c.top, kY, -kForce);
  return c;
}

Settings column_settings(double g) {
  Settings s;
  s.time_step = 1e-3;
  s.tolerance = 1e-8;
  s.gravity = Vec2(0.0, -g);
  return s;
}

// Contact records sorted from the top of the column down.
std::vector<ContactRecord> records_top_down(const World& w) {
  std::vector<ContactRecord> rec;
  w.contact_records(rec);
  std::sort(rec.begin(), rec.end(), [](const ContactRecord& a, const ContactRecord& b) {
    return a.point.y() > b.point.y();
  });
  return rec;
}

void run_column_and_check(double g) {
  Column c = make_column(column_settings(g));
  const double disk_mass = c.world.bodies().mass[c.disks[0]];
  ASSERT_NEAR(disk_mass, std::numbers::pi / 4.0, 1e-15);
  double worst = 0.0;
  for (int step = 0; step < 500; ++step) {
    const StepReport r = c.world.step();
    ASSERT_TRUE(r.converged) << "step " << r.step;
    ASSERT_EQ(r.contacts, kDisks + 1);
    // The first step solves to the NLGS tolerance (velocity residuals ~1e-8 leave force errors
    // ~1e-7); each later step starts from the last reactions and sweeps at least check_every
    // times, so the error contracts step after step down to round-off by about step 60.
    if (step < 100) continue;
    const std::vector<ContactRecord> rec = records_top_down(c.world);
    ASSERT_EQ(rec.size(), static_cast<std::size_t>(kDisks + 1));
    for (int k = 0; k <= kDisks; ++k) {
      const double expected = kForce + kWallMass * g + k * disk_mass * g;
      const double err = std::abs(rec[k].fn - expected) / expected;
      worst = std::max(worst, err);
      ASSERT_LT(err, 1e-11) << "contact " << k << " from the top at step " << r.step << ": fn "
                            << rec[k].fn << ", expected " << expected;
      // Normal along y (either orientation), no friction needed.
      EXPECT_NEAR(std::abs(rec[k].normal.y()), 1.0, 1e-15);
      EXPECT_LT(std::abs(rec[k].ft), 1e-9 * expected);
    }
  }
  // The column does not move: the top wall and every disk stay where they were built.
  const BodyTable& b = c.world.bodies();
  EXPECT_LT(std::abs(b.position[c.top].y() - kDisks), 1e-9);
  for (int i = 0; i < kDisks; ++i) {
    EXPECT_LT((b.position[c.disks[i]] - Vec2(0.0, 0.5 + i)).norm(), 1e-9);
    EXPECT_LT(b.velocity[c.disks[i]].norm(), 1e-9);
  }
  std::printf("[statics g=%g] worst relative contact force error %.3g\n", g, worst);
}

TEST(Statics, ColumnWithoutGravityCarriesTheAppliedForceEverywhere) {
  run_column_and_check(0.0);
}

TEST(Statics, ColumnUnderGravityCarriesTheWeightAbove) {
  run_column_and_check(9.81);
}

// The first step alone already finds the static forces (the chain is rigid, so the solution of
// one step is the equilibrium), up to the NLGS tolerance.
TEST(Statics, FirstStepFindsTheEquilibriumToTheTolerance) {
  const double g = 2.0;
  Column c = make_column(column_settings(g));
  const double disk_mass = c.world.bodies().mass[c.disks[0]];
  const StepReport r = c.world.step();
  ASSERT_TRUE(r.converged);
  const std::vector<ContactRecord> rec = records_top_down(c.world);
  ASSERT_EQ(rec.size(), static_cast<std::size_t>(kDisks + 1));
  for (int k = 0; k <= kDisks; ++k) {
    const double expected = kForce + kWallMass * g + k * disk_mass * g;
    EXPECT_NEAR(rec[k].fn, expected, 1e-5 * expected) << "contact " << k;
  }
}

// An RCR (lambda 3) lying flat on a fixed wall under gravity rests on its two core ends: two
// contacts (features 1 and 2), each carrying half the weight, and it never moves.
TEST(Statics, RcrLyingOnAWallCarriesHalfItsWeightAtEachEnd) {
  const double g = 9.81;
  Settings s;
  s.time_step = 1e-3;
  s.tolerance = 1e-8;
  s.gravity = Vec2(0.0, -g);
  World w(s);
  w.add_wall(0.0, +1, 1.0);
  const Vec2 start(0.25, 0.5);
  const BodyId rcr = w.add_grain(start, 0.0, 1.0, 3.0);
  const double weight = w.bodies().mass[rcr] * g;
  ASSERT_NEAR(w.bodies().mass[rcr], std::numbers::pi / 4.0 + 2.0, 1e-15);

  std::vector<ContactRecord> rec;
  double worst_sum = 0.0, worst_half = 0.0, worst_dy = 0.0, worst_dx = 0.0, worst_angle = 0.0,
         worst_w = 0.0;
  for (int step = 0; step < 10000; ++step) {
    const StepReport r = w.step();
    ASSERT_TRUE(r.converged) << "step " << r.step;
    w.contact_records(rec);
    ASSERT_EQ(rec.size(), 2u) << "step " << r.step;
    std::sort(rec.begin(), rec.end(),
              [](const ContactRecord& a, const ContactRecord& b) { return a.feature < b.feature; });
    ASSERT_EQ(rec[0].feature, 1);
    ASSERT_EQ(rec[1].feature, 2);
    EXPECT_NEAR(rec[0].point.x(), start.x() - 1.0, 1e-12);
    EXPECT_NEAR(rec[1].point.x(), start.x() + 1.0, 1e-12);
    const BodyTable& b = w.bodies();
    worst_dy = std::max(worst_dy, std::abs(b.position[rcr].y() - start.y()));
    worst_dx = std::max(worst_dx, std::abs(b.position[rcr].x() - start.x()));
    worst_angle = std::max(worst_angle, std::abs(b.angle[rcr]));
    worst_w = std::max(worst_w, std::abs(b.angular_velocity[rcr]));
    if (step < 100) continue;  // as for the column: round-off once the warm start has settled
    worst_sum = std::max(worst_sum, std::abs(rec[0].fn + rec[1].fn - weight) / weight);
    worst_half = std::max({worst_half, std::abs(rec[0].fn - 0.5 * weight) / weight,
                           std::abs(rec[1].fn - 0.5 * weight) / weight});
  }
  std::printf(
      "[rcr on wall] |sum-mg|/mg %.3g, |fn-mg/2|/mg %.3g, |dy| %.3g, |dx| %.3g, "
      "|angle| %.3g, |w| %.3g\n",
      worst_sum, worst_half, worst_dy, worst_dx, worst_angle, worst_w);
  EXPECT_LT(worst_sum, 1e-9);
  EXPECT_LT(worst_half, 1e-9);
  EXPECT_LT(worst_dy, 1e-12);
  EXPECT_LT(worst_dx, 1e-12);
  EXPECT_LT(worst_angle, 1e-12);
  EXPECT_LT(worst_w, 1e-12);
}

}  // namespace
}  // namespace granular
