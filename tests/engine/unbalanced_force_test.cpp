// The grains' unbalanced force in the step report (engine/diagnostics.hpp): m |dv| / dt of each
// grain, over the mean normal contact force, against cases with an exact answer.
#include <gtest/gtest.h>

#include "engine/world.hpp"

namespace granular {
namespace {

struct Scene {
  World world;
  BodyId disk;
};

// A disk of size 1 on a fixed floor under gravity g = 1, friction `mu`, tight tolerance.
Scene disk_on_floor(double mu) {
  Settings s;
  s.gravity = Vec2(0.0, -1.0);
  s.time_step = 1e-3;
  s.tolerance = 1e-10;
  s.max_iterations = 100000;
  s.friction = FrictionTable(mu);
  World w(s);
  w.add_wall(0.0, +1, 1.0);
  const BodyId disk = w.add_grain(Vec2(0.0, 0.5), 0.0, 1.0, 1.0);
  return {std::move(w), disk};
}

TEST(UnbalancedForce, ZeroForAGrainAtRest) {
  Scene sc = disk_on_floor(0.4);
  for (int k = 0; k < 20; ++k)
    sc.world.step();
  const StepReport r = sc.world.step();
  ASSERT_EQ(r.active_contacts, 1);
  EXPECT_NEAR(r.unbalanced_mean, 0.0, 1e-8);
  EXPECT_NEAR(r.unbalanced_max, 0.0, 1e-8);
}

// Pushed sideways by F = 0.5 m g with its rotation held, the disk slides: the floor's friction
// is mu N = 0.2 m g, so the net force is 0.3 m g against the contact force N = m g.
TEST(UnbalancedForce, ASlidingGrainCarriesItsNetForce) {
  Scene sc = disk_on_floor(0.2);
  World& w = sc.world;
  for (int k = 0; k < 20; ++k)
    w.step();
  const double m = w.bodies().mass[sc.disk];
  w.set_dof(sc.disk, kRot, DofMode::Imposed, 0.0);
  w.set_force(sc.disk, kX, 0.5 * m);
  for (int k = 0; k < 5; ++k)
    w.step();
  const StepReport r = w.step();
  ASSERT_EQ(r.active_contacts, 1);
  EXPECT_NEAR(r.unbalanced_mean, 0.3, 1e-6);
  EXPECT_NEAR(r.unbalanced_max, 0.3, 1e-6);
}

// No contact carries a force (a disk in free fall): nothing to compare with, reported as 0.
TEST(UnbalancedForce, ZeroWithoutContactForces) {
  Settings s;
  s.gravity = Vec2(0.0, -1.0);
  World w(s);
  w.add_grain(Vec2(0.0, 5.0), 0.0, 1.0, 1.0);
  const StepReport r = w.step();
  EXPECT_EQ(r.unbalanced_mean, 0.0);
  EXPECT_EQ(r.unbalanced_max, 0.0);
}

}  // namespace
}  // namespace granular
