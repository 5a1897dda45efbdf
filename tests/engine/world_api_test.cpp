#include "engine/world.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>
#include "tests/support/refusal.hpp"

namespace granular {
namespace {
using testing::refusal;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

struct Poses {
  std::vector<Vec2> centre, axis;
};

Poses poses(const World& w) {
  return {w.contactors().centre, w.contactors().axis};
}

void expect_same_poses(const Poses& a, const Poses& b, double tol) {
  ASSERT_EQ(a.centre.size(), b.centre.size());
  for (std::size_t k = 0; k < a.centre.size(); ++k) {
    EXPECT_NEAR(a.centre[k].x(), b.centre[k].x(), tol) << "contactor " << k;
    EXPECT_NEAR(a.centre[k].y(), b.centre[k].y(), tol) << "contactor " << k;
    EXPECT_NEAR(a.axis[k].x(), b.axis[k].x(), tol) << "contactor " << k;
    EXPECT_NEAR(a.axis[k].y(), b.axis[k].y(), tol) << "contactor " << k;
  }
}

TEST(WorldApi, AttachGrainToWall) {
  World w{Settings{}};  // no gravity
  const BodyId wall = w.add_wall(0.0, +1, 5.0);
  const BodyId grain = w.add_grain(Vec2(1.0, 1.0), 0.3, 1.0, 2.0);  // clear of the wall
  const double mg = rcr_area(1.0, 2.0), ig = rcr_polar_moment(1.0, 2.0);
  ASSERT_DOUBLE_EQ(w.bodies().mass[grain], mg);

  // One step with zero velocities refreshes the contactor poses and moves nothing.
  w.step();
  const Poses before = poses(w);
  EXPECT_NEAR(before.centre[1].x(), 1.0, 1e-15);
  EXPECT_NEAR(before.centre[1].y(), 1.0, 1e-15);
  EXPECT_NEAR(before.axis[1].x(), std::cos(0.3), 1e-15);
  EXPECT_NEAR(before.axis[1].y(), std::sin(0.3), 1e-15);

  w.attach(grain, wall);
  const BodyTable& b = w.bodies();
  const double m = 5.0 + mg;
  EXPECT_DOUBLE_EQ(b.mass[wall], m);
  // Centre of mass: the wall's body sits at (0, 0), the grain's at (1, 1).
  const Vec2 com(mg / m, mg / m);
  EXPECT_NEAR(b.position[wall].x(), com.x(), 1e-15);
  EXPECT_NEAR(b.position[wall].y(), com.y(), 1e-15);
  // Polar moment about the new centre (a wall's own "inertia" is its mass, see add_wall).
  const double inertia =
      5.0 + 5.0 * com.squaredNorm() + ig + mg * (Vec2(1.0, 1.0) - com).squaredNorm();
  EXPECT_NEAR(b.inertia[wall], inertia, 1e-13 * inertia);
  // The grain body is emptied.
  EXPECT_EQ(b.absorbed[grain], 1);
  EXPECT_EQ(b.mass[grain], 0.0);
  EXPECT_FALSE(b.movable(grain));
  EXPECT_EQ(w.contactors().body[1], wall);
  EXPECT_EQ(w.contactors().origin[1], grain);
  EXPECT_EQ(b.has_wall[wall], 1);

  // The contactors did not move: same world centres and axes after a refresh.
  w.step();
  const Poses after = poses(w);
  expect_same_poses(before, after, 1e-14);
  EXPECT_NEAR(after.centre[0].y(), 0.0, 1e-15);  // the wall level is unchanged

  // Drive the composite along x: the glued grain follows.
  const double v = 0.7, dt = w.settings().time_step;
  w.set_dof(wall, kX, DofMode::Imposed, v);
  w.step();  // moves the bodies by v dt
  w.step();  // poses refreshed at this step's mid-step configuration: 1.5 v dt (theta 0.5)
  const Poses moved = poses(w);
  EXPECT_NEAR(moved.centre[1].x(), before.centre[1].x() + 1.5 * v * dt, 1e-14);
  EXPECT_NEAR(moved.centre[1].y(), before.centre[1].y(), 1e-15);
  EXPECT_NEAR(moved.axis[1].x(), before.axis[1].x(), 1e-15);
  EXPECT_NEAR(moved.axis[1].y(), before.axis[1].y(), 1e-15);
  EXPECT_NEAR(moved.centre[0].y(), 0.0, 1e-15);
  EXPECT_NEAR(b.position[wall].x(), com.x() + 2.0 * v * dt, 1e-14);
  // The absorbed body itself stays where it was.
  EXPECT_EQ(b.position[grain].x(), 1.0);
  EXPECT_EQ(b.position[grain].y(), 1.0);
}

TEST(WorldApi, AttachedGrainOnAWallPushesAFreeGrain) {
  // A wall with a disk glued on it, driven along x, meets a free disk lying on a frictionless
  // floor: the free disk is pushed ahead at the wall's speed (perfectly inelastic contact).
  Settings s;
  s.friction = FrictionTable(0.0);
  World w{s};
  const BodyId floor = w.add_wall(0.0, +1, 1.0);
  const BodyId pusher = w.add_wall(50.0, -1, 1.0);  // a top wall far above: never touched
  const BodyId glued = w.add_grain(Vec2(0.0, 0.5), 0.0, 1.0, 1.0);
  const BodyId loose = w.add_grain(Vec2(1.005, 0.5), 0.0, 1.0, 1.0);
  w.attach(glued, pusher);
  w.set_dof(pusher, kX, DofMode::Imposed, 1.0);
  for (int i = 0; i < 20; ++i)
    w.step();
  EXPECT_NEAR(w.bodies().velocity[loose].x(), 1.0, 1e-9);
  EXPECT_NEAR(w.bodies().velocity[loose].y(), 0.0, 1e-12);
  EXPECT_NEAR(w.bodies().angular_velocity[loose], 0.0, 1e-12);
  EXPECT_EQ(w.bodies().velocity[pusher].x(), 1.0);
  // Touching, not overlapping: the glued disk's centre leads the loose one by one diameter.
  const Vec2 lead = w.contactors().centre[3] - w.contactors().centre[2];
  EXPECT_NEAR(lead.x(), 1.0, 2e-3);
  EXPECT_GT(lead.x(), 1.0 - 1e-3);
  EXPECT_EQ(w.bodies().position[floor].x(), 0.0);
}

TEST(WorldApi, AttachGrainToGrainKeepsWorldPosesAndMovesRigidly) {
  World w{Settings{}};
  const BodyId a = w.add_grain(Vec2(0.0, 0.0), 0.4, 1.0, 3.0);
  const BodyId g = w.add_grain(Vec2(3.0, 1.5), 1.1, 0.8, 2.0);
  w.step();
  const Poses before = poses(w);
  const double ma = w.bodies().mass[a], mgr = w.bodies().mass[g];
  const double ia = w.bodies().inertia[a], ig = w.bodies().inertia[g];
  w.attach(g, a);
  const double m = ma + mgr;
  const Vec2 com = Vec2(3.0, 1.5) * (mgr / m);
  EXPECT_NEAR(w.bodies().mass[a], m, 1e-14);
  EXPECT_NEAR(w.bodies().position[a].x(), com.x(), 1e-15);
  EXPECT_NEAR(w.bodies().position[a].y(), com.y(), 1e-15);
  const double inertia =
      ia + ma * com.squaredNorm() + ig + mgr * (Vec2(3.0, 1.5) - com).squaredNorm();
  EXPECT_NEAR(w.bodies().inertia[a], inertia, 1e-13 * inertia);
  w.step();
  expect_same_poses(before, poses(w), 1e-14);

  // Spin the composite: the two contactors keep their distance and relative angle, and turn
  // about the composite's centre of mass.
  const double omega = 2.0;
  w.set_velocity(a, Vec2(0.0, 0.0), omega);
  const double dist0 = (before.centre[1] - before.centre[0]).norm();
  const double rel0 = cross(before.axis[0], before.axis[1]);
  for (int i = 0; i < 50; ++i)
    w.step();
  const Poses p = poses(w);
  EXPECT_NEAR((p.centre[1] - p.centre[0]).norm(), dist0, 1e-12);
  EXPECT_NEAR(cross(p.axis[0], p.axis[1]), rel0, 1e-12);
  EXPECT_NEAR(w.bodies().position[a].x(), com.x(), 1e-15);
  EXPECT_NEAR(w.bodies().position[a].y(), com.y(), 1e-15);
  // Poses are those of the last step's mid-step configuration: 49.5 steps of rotation.
  const double turned = 49.5 * w.settings().time_step * omega;
  EXPECT_NEAR(p.axis[1].x(), std::cos(1.1 + turned), 1e-12);
  EXPECT_NEAR(p.axis[1].y(), std::sin(1.1 + turned), 1e-12);
  const Vec2 arm0 = before.centre[1] - com;
  const Vec2 arm = rotate(arm0, std::cos(turned), std::sin(turned));
  EXPECT_NEAR(p.centre[1].x(), com.x() + arm.x(), 1e-12);
  EXPECT_NEAR(p.centre[1].y(), com.y() + arm.y(), 1e-12);
}

TEST(WorldApi, AttachAcrossThePeriodicBoundary) {
  Settings s;
  s.period_origin = -1.0;
  s.period_length = 10.0;
  World w{s};
  const BodyId wall = w.add_wall(0.0, +1, 2.0);  // its body sits at x = origin = -1
  ASSERT_EQ(w.bodies().position[wall].x(), -1.0);
  // Just inside the far end of the period: its minimum image is 0.2 to the left of the wall.
  const BodyId grain = w.add_grain(Vec2(8.8, 1.0), 0.0, 1.0, 1.0);
  w.step();
  const Poses before = poses(w);
  w.attach(grain, wall);
  const double mg = w.bodies().mass[wall] - 2.0;
  const double shift = -0.2 * mg / (2.0 + mg);
  // The new centre of mass is left of the origin, wrapped to the far end of the period.
  EXPECT_NEAR(w.bodies().position[wall].x(), 9.0 + shift, 1e-13);
  EXPECT_NEAR(w.bodies().position[wall].y(), mg / (2.0 + mg), 1e-15);
  w.step();
  expect_same_poses(before, poses(w), 1e-13);
  // Moving the composite right carries the grain across the boundary, wrapped.
  w.set_dof(wall, kX, DofMode::Imposed, 50.0);
  for (int i = 0; i < 11; ++i)
    w.step();  // 10.5 steps of 0.05 reflected in the (mid-step) poses
  EXPECT_NEAR(w.contactors().centre[1].x(), -1.0 + 0.3 + 0.025, 1e-12);
  EXPECT_NEAR(w.contactors().centre[1].y(), 1.0, 1e-15);
  EXPECT_NEAR(w.contactors().centre[0].y(), 0.0, 1e-15);
}

TEST(WorldApi, AttachRefusesBadIds) {
  World w{Settings{}};
  const BodyId wall = w.add_wall(0.0, +1, 1.0);
  const BodyId g1 = w.add_grain(Vec2(0.0, 2.0), 0.0, 1.0, 1.0);
  const BodyId g2 = w.add_grain(Vec2(2.0, 2.0), 0.0, 1.0, 1.0);
  EXPECT_TRUE(contains(refusal([&] { w.attach(42, wall); }), "42"));
  EXPECT_TRUE(contains(refusal([&] { w.attach(g1, 43); }), "43"));
  EXPECT_TRUE(contains(refusal([&] { w.attach(g1, g1); }), "itself"));
  w.attach(g1, wall);
  EXPECT_TRUE(contains(refusal([&] { w.attach(g1, wall); }), "already attached"));
  EXPECT_TRUE(contains(refusal([&] { w.attach(g2, g1); }), "attached elsewhere"));
}

TEST(WorldApi, WallsCannotRotate) {
  World w{Settings{}};
  const BodyId wall = w.add_wall(0.0, +1, 1.0);
  const std::string msg = refusal([&] { w.set_dof(wall, kRot, DofMode::Free); });
  EXPECT_TRUE(contains(msg, "wall")) << msg;
  EXPECT_TRUE(contains(msg, "rotate")) << msg;
  EXPECT_EQ(w.bodies().mode[wall][kRot], DofMode::Imposed);
  // Translations may be freed, and the rotation may be imposed.
  EXPECT_NO_THROW(w.set_dof(wall, kY, DofMode::Free));
  EXPECT_NO_THROW(w.set_dof(wall, kX, DofMode::Free));
  EXPECT_NO_THROW(w.set_dof(wall, kRot, DofMode::Imposed, 0.0));
  // A composite that carries a wall cannot rotate either.
  const BodyId g = w.add_grain(Vec2(0.0, 2.0), 0.0, 1.0, 1.0);
  w.attach(g, wall);
  EXPECT_THROW(w.set_dof(wall, kRot, DofMode::Free), std::invalid_argument);
  // An absorbed body has no degrees of freedom left to free.
  const std::string absorbed = refusal([&] { w.set_dof(g, kX, DofMode::Free); });
  EXPECT_TRUE(contains(absorbed, "attached")) << absorbed;
}

// Gluing a wall onto a free grain, attach(wall, grain), would give a body that carries a wall
// and can rotate, which set_dof forbids ("walls cannot rotate"): the wall contactor would swing
// about the composite's centre while detection still treats it as the horizontal line y = centre.y
// (narrow_phase WallLine). attach refuses it.
TEST(WorldApi, AttachingAWallOntoAFreeGrainMustNotLeaveItRotating) {
  World w{Settings{}};
  const BodyId wall = w.add_wall(5.0, -1, 1.0);
  const BodyId grain = w.add_grain(Vec2(0.0, 1.0), 0.0, 1.0, 1.0);
  // Refused, naming the body, and nothing changes.
  try {
    w.attach(wall, grain);
    ADD_FAILURE() << "attaching a wall onto a grain was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("carries a wall"), std::string::npos) << e.what();
  }
  EXPECT_EQ(w.bodies().absorbed[wall], 0);
  EXPECT_EQ(w.bodies().has_wall[grain], 0);
  EXPECT_EQ(w.bodies().mode[grain][kRot], DofMode::Free);
}

TEST(WorldApi, DofAndForceRefuseBadValuesByName) {
  World w{Settings{}};
  const BodyId g = w.add_grain(Vec2(0.0, 2.0), 0.0, 1.0, 1.0);
  {
    const std::string msg = refusal([&] { w.set_dof(7, kX, DofMode::Free); });
    EXPECT_TRUE(contains(msg, "body id")) << msg;
    EXPECT_TRUE(contains(msg, "7")) << msg;
  }
  {
    const std::string msg = refusal([&] { w.set_dof(g, kY, DofMode::Imposed, kNan); });
    EXPECT_TRUE(contains(msg, "imposed velocity")) << msg;
    EXPECT_TRUE(contains(msg, "nan")) << msg;
  }
  {
    const std::string msg = refusal([&] { w.set_dof(g, static_cast<Axis>(3), DofMode::Free); });
    EXPECT_TRUE(contains(msg, "axis")) << msg;
    EXPECT_TRUE(contains(msg, "3")) << msg;
  }
  {
    const std::string msg = refusal([&] { w.set_force(9, kY, 1.0); });
    EXPECT_TRUE(contains(msg, "body id")) << msg;
    EXPECT_TRUE(contains(msg, "9")) << msg;
  }
  {
    const std::string msg = refusal([&] { w.set_force(g, kY, kNan); });
    EXPECT_TRUE(contains(msg, "force")) << msg;
    EXPECT_TRUE(contains(msg, "nan")) << msg;
  }
  {
    const std::string msg = refusal([&] { w.set_force(g, static_cast<Axis>(-1), 1.0); });
    EXPECT_TRUE(contains(msg, "axis")) << msg;
  }
  {
    const std::string msg = refusal([&] { w.set_velocity(5, Vec2(0.0, 0.0), 0.0); });
    EXPECT_TRUE(contains(msg, "body id")) << msg;
  }
  EXPECT_THROW(w.set_velocity(g, Vec2(kNan, 0.0), 0.0), std::invalid_argument);
  EXPECT_THROW(w.set_velocity(g, Vec2(0.0, 0.0), kNan), std::invalid_argument);
  EXPECT_THROW(w.add_wall(0.0, 0, 1.0), std::invalid_argument);
  EXPECT_THROW(w.add_wall(0.0, +1, 0.0), std::invalid_argument);
  EXPECT_THROW(w.add_grain(Vec2(0.0, 0.0), 0.0, 1.0, 1.0, -1), std::invalid_argument);
  // The refused calls changed nothing.
  EXPECT_EQ(w.bodies().force[g][kY], 0.0);
  EXPECT_EQ(w.bodies().mode[g][kY], DofMode::Free);
  EXPECT_EQ(w.bodies().velocity[g].x(), 0.0);
}

TEST(WorldApi, ImposedAndFreeAxesMoveAsSet) {
  Settings s;
  s.gravity = Vec2(0.0, -2.0);
  World w{s};
  const BodyId g = w.add_grain(Vec2(0.0, 10.0), 0.0, 1.0, 1.0);
  const double m = w.bodies().mass[g];
  w.set_dof(g, kX, DofMode::Imposed, 0.25);
  w.set_force(g, kY, 3.0 * m);  // net acceleration +1 along y
  w.set_force(g, kX, 100.0);    // ignored on an imposed axis
  const int steps = 100;
  for (int i = 0; i < steps; ++i)
    w.step();
  const double t = steps * s.time_step;
  EXPECT_NEAR(w.bodies().velocity[g].x(), 0.25, 1e-15);
  EXPECT_NEAR(w.bodies().velocity[g].y(), 1.0 * t, 1e-12);
  EXPECT_NEAR(w.bodies().position[g].x(), 0.25 * t, 1e-12);
  // Mid-point rule on constant acceleration: exact, y = y0 + a t^2 / 2.
  EXPECT_NEAR(w.bodies().position[g].y(), 10.0 + 0.5 * t * t, 1e-12);
  EXPECT_NEAR(w.time(), t, 1e-12);
  // set_velocity keeps the imposed axis at its imposed value.
  w.set_velocity(g, Vec2(5.0, 6.0), 0.5);
  EXPECT_EQ(w.bodies().velocity[g].x(), 0.25);
  EXPECT_EQ(w.bodies().velocity[g].y(), 6.0);
  EXPECT_EQ(w.bodies().angular_velocity[g], 0.5);
}

// A triangular pile of touching disks on a fixed floor, under gravity.
void build_pile(World& w, int rows) {
  w.add_wall(0.0, +1, 1.0);
  const double h = std::sqrt(3.0) / 2.0;
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < rows - j; ++i)
      w.add_grain(Vec2(i + 0.5 * j, 0.5 + j * h), 0.0, 1.0, 1.0);
}

TEST(WorldApi, StepThatCannotConvergeIsReportedAndCounted) {
  Settings s;
  s.gravity = Vec2(0.0, -1.0);
  s.max_iterations = 1;
  World w{s};
  build_pile(w, 8);
  const int steps = 12;
  for (int i = 1; i <= steps; ++i) {
    const StepReport r = w.step();
    EXPECT_FALSE(r.converged) << "step " << i;
    EXPECT_EQ(r.iterations, 1);
    EXPECT_GT(r.residual, s.tolerance);
    EXPECT_GT(r.contacts, 50);
    EXPECT_EQ(r.step, i);
    EXPECT_EQ(w.stats().steps_not_converged, i);
  }
  EXPECT_EQ(w.stats().steps, steps);
  EXPECT_EQ(w.stats().total_iterations, steps);
  EXPECT_FALSE(w.last_report().converged);

  // The same pile with the default cap converges.
  s.max_iterations = Settings{}.max_iterations;
  World ok{s};
  build_pile(ok, 8);
  const StepReport r = ok.step();
  EXPECT_TRUE(r.converged);
  EXPECT_GT(r.iterations, 1);
  EXPECT_LT(r.residual, s.tolerance);
  EXPECT_EQ(ok.stats().steps_not_converged, 0);
  EXPECT_EQ(ok.stats().total_iterations, r.iterations);
}

}  // namespace
}  // namespace granular
