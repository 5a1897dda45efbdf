// Coulomb friction on an incline. Walls are horizontal lines in this engine, so the incline is
// the wall y = 0 and gravity is tilted instead: g = G (sin a, -cos a) for an incline at angle a.
//
// References (rigid bodies, exact Coulomb friction):
//  - a block (a flat RCR) sticks when tan a <= mu, else slides with acceleration
//    G (sin a - mu cos a);
//  - a disk rolls without slipping, with acceleration (2/3) G sin a, when tan a <= 3 mu, else
//    it slides with acceleration G (sin a - mu cos a) while friction spins it up at
//    mu m G cos a r / I.
// Under constant forces the mid-point rule (theta = 1/2) integrates these motions exactly, so
// the measured accelerations must match to the NLGS tolerance.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "engine/world.hpp"

namespace granular {
namespace {

constexpr double kG = 9.81;
constexpr double kDt = 1e-3;

struct Incline {
  World world;
  BodyId body;
};

Incline make_incline(double slope_angle, double mu, double lambda) {
  Settings s;
  s.time_step = kDt;
  s.tolerance = 1e-10;
  s.friction = FrictionTable(mu);
  s.gravity = kG * Vec2(std::sin(slope_angle), -std::cos(slope_angle));
  Incline inc{World(s), 0};
  inc.world.add_wall(0.0, +1, 1.0);
  // Lying flat (core along x) and touching the wall: gap 0 at every contact.
  inc.body = inc.world.add_grain(Vec2(0.0, 0.5), 0.0, 1.0, lambda);
  return inc;
}

struct Motion {
  double acceleration;    // v_x(T) / T
  double x_acceleration;  // 2 x(T) / T^2
  double angular_accel;   // w(T) / T
  double max_abs_vy;      // over the run
  double max_abs_angle;   // over the run
  double max_abs_slip;    // |v_x + w r| at the contact of a disk (r = 1/2)
  int min_contacts, max_contacts;
};

Motion run(Incline& inc, int steps) {
  Motion m{0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1 << 30, 0};
  const BodyTable& b = inc.world.bodies();
  const double x0 = b.position[inc.body].x();
  for (int k = 0; k < steps; ++k) {
    const StepReport r = inc.world.step();
    EXPECT_TRUE(r.converged) << "step " << r.step;
    m.min_contacts = std::min(m.min_contacts, r.active_contacts);
    m.max_contacts = std::max(m.max_contacts, r.active_contacts);
    m.max_abs_vy = std::max(m.max_abs_vy, std::abs(b.velocity[inc.body].y()));
    m.max_abs_angle = std::max(m.max_abs_angle, std::abs(b.angle[inc.body]));
    m.max_abs_slip = std::max(
        m.max_abs_slip, std::abs(b.velocity[inc.body].x() + 0.5 * b.angular_velocity[inc.body]));
  }
  const double t = inc.world.time();
  m.acceleration = b.velocity[inc.body].x() / t;
  m.x_acceleration = 2.0 * (b.position[inc.body].x() - x0) / (t * t);
  m.angular_accel = b.angular_velocity[inc.body] / t;
  return m;
}

TEST(Friction, RcrSticksBelowTheFrictionAngle) {
  const double mu = 0.5, a = std::atan(0.9 * mu);  // tan a = 0.45 < mu
  Incline inc = make_incline(a, mu, 3.0);
  const BodyTable& b = inc.world.bodies();
  double max_v = 0.0;
  for (int k = 0; k < 3000; ++k) {
    const StepReport r = inc.world.step();
    ASSERT_TRUE(r.converged);
    ASSERT_EQ(r.active_contacts, 2);
    max_v = std::max({max_v, b.velocity[inc.body].norm(), std::abs(b.angular_velocity[inc.body])});
  }
  std::printf("[stick] max |v|, |w| %.3g, |x| %.3g\n", max_v, std::abs(b.position[inc.body].x()));
  EXPECT_LT(max_v, 1e-12);
  EXPECT_LT(std::abs(b.position[inc.body].x()), 1e-12);
  EXPECT_LT(std::abs(b.position[inc.body].y() - 0.5), 1e-12);
  EXPECT_LT(std::abs(b.angle[inc.body]), 1e-12);

  // Friction holds the tangential weight exactly, the normal forces the normal weight.
  std::vector<ContactRecord> rec;
  inc.world.contact_records(rec);
  ASSERT_EQ(rec.size(), 2u);
  const double mg = b.mass[inc.body] * kG;
  // Normal from the grain to the wall is -y and the tangent perp(n) = +x: the force on the wall
  // is ft along +x, so the wall pushes the grain up the slope (-x) by the sum of ft.
  EXPECT_NEAR(rec[0].fn + rec[1].fn, mg * std::cos(a), 1e-9 * mg);
  EXPECT_NEAR(rec[0].ft + rec[1].ft, mg * std::sin(a), 1e-9 * mg);
  for (const ContactRecord& c : rec)
    EXPECT_LE(std::abs(c.ft), mu * c.fn * (1.0 + 1e-12));
}

TEST(Friction, RcrSlidesAboveTheFrictionAngleAtTheCoulombAcceleration) {
  const double mu = 0.3, a = std::atan(0.5);  // tan a = 0.5 > mu
  Incline inc = make_incline(a, mu, 3.0);
  const Motion m = run(inc, 4000);
  const double expected = kG * (std::sin(a) - mu * std::cos(a));
  const double rel = std::abs(m.acceleration - expected) / expected;
  const double rel_x = std::abs(m.x_acceleration - expected) / expected;
  std::printf("[slide] a %.15g expected %.15g rel %.3g (from x: %.3g), |vy| %.3g, |angle| %.3g\n",
              m.acceleration, expected, rel, rel_x, m.max_abs_vy, m.max_abs_angle);
  EXPECT_LT(rel, 1e-9);
  EXPECT_LT(rel_x, 1e-9);
  // Both ends stay loaded and the block neither lifts nor tips.
  EXPECT_EQ(m.min_contacts, 2);
  EXPECT_LT(m.max_abs_vy, 1e-10);
  EXPECT_LT(m.max_abs_angle, 1e-10);
}

TEST(Friction, FrictionlessRcrSlidesAtGSinA) {
  const double a = 0.2;
  Incline inc = make_incline(a, 0.0, 3.0);
  const Motion m = run(inc, 2000);
  const double expected = kG * std::sin(a);
  const double rel = std::abs(m.acceleration - expected) / expected;
  std::printf("[frictionless] rel error %.3g\n", rel);
  EXPECT_LT(rel, 1e-9);
  EXPECT_LT(std::abs(m.x_acceleration - expected) / expected, 1e-9);
  EXPECT_LT(m.max_abs_angle, 1e-12);
}

TEST(Friction, DiskRollsWithoutSlippingAtTwoThirdsGSinA) {
  const double mu = 0.8, a = std::atan(1.0);  // tan a = 1 < 3 mu: rolling
  Incline inc = make_incline(a, mu, 1.0);
  const Motion m = run(inc, 4000);
  const double expected = 2.0 / 3.0 * kG * std::sin(a);
  const double rel = std::abs(m.acceleration - expected) / expected;
  // Rolling in +x turns the disk clockwise: w = -v / r.
  const double rel_w = std::abs(m.angular_accel + expected / 0.5) / (expected / 0.5);
  std::printf("[roll] a %.15g expected %.15g rel %.3g, angular rel %.3g, max slip %.3g\n",
              m.acceleration, expected, rel, rel_w, m.max_abs_slip);
  EXPECT_LT(rel, 1e-9);
  EXPECT_LT(rel_w, 1e-9);
  EXPECT_LT(m.max_abs_slip, 1e-9);
  EXPECT_EQ(m.min_contacts, 1);
  EXPECT_LT(m.max_abs_vy, 1e-10);
}

TEST(Friction, DiskSlidesAndSpinsUpAboveThreeTimesMu) {
  const double mu = 0.1, a = std::atan(0.5);  // tan a = 0.5 > 3 mu: sliding
  Incline inc = make_incline(a, mu, 1.0);
  const BodyTable& b = inc.world.bodies();
  const double mass = b.mass[inc.body], inertia = b.inertia[inc.body];
  const Motion m = run(inc, 3000);
  const double expected = kG * (std::sin(a) - mu * std::cos(a));
  const double expected_w = -mu * mass * kG * std::cos(a) * 0.5 / inertia;
  const double rel = std::abs(m.acceleration - expected) / expected;
  const double rel_w = std::abs(m.angular_accel - expected_w) / std::abs(expected_w);
  std::printf("[disk slide] rel %.3g, angular rel %.3g\n", rel, rel_w);
  EXPECT_LT(rel, 1e-9);
  EXPECT_LT(rel_w, 1e-9);
  EXPECT_GT(m.max_abs_slip, 1.0);  // it really slides
}

// Just either side of the friction angle (tan a = mu (1 -+ 1%)): sticks, or slides with the
// small Coulomb acceleration (a sensitive check: 1% of the tangential weight is left).
TEST(Friction, RcrAtThresholdSticksOrSlidesOnTheRightSide) {
  const double mu = 0.4;
  {
    Incline inc = make_incline(std::atan(0.99 * mu), mu, 3.0);
    const Motion m = run(inc, 2000);
    EXPECT_LT(std::abs(m.acceleration), 1e-12);
    EXPECT_LT(std::abs(inc.world.bodies().position[inc.body].x()), 1e-12);
  }
  {
    const double a = std::atan(1.01 * mu);
    Incline inc = make_incline(a, mu, 3.0);
    const Motion m = run(inc, 2000);
    const double expected = kG * (std::sin(a) - mu * std::cos(a));
    const double rel = std::abs(m.acceleration - expected) / expected;
    std::printf("[threshold slide] a %.6g, rel %.3g\n", m.acceleration, rel);
    EXPECT_LT(rel, 1e-9);
  }
}

// Launched up the slope (tan a < mu), the block decelerates at G (sin a + mu cos a), friction
// now pointing down the slope, stops at the predicted distance and then sticks for good.
TEST(Friction, RcrLaunchedUpTheSlopeStopsAndSticks) {
  const double mu = 0.5, a = std::atan(0.3);
  Incline inc = make_incline(a, mu, 3.0);
  const double v0 = -2.0;  // up the slope is -x
  inc.world.set_velocity(inc.body, Vec2(v0, 0.0), 0.0);
  const BodyTable& b = inc.world.bodies();
  const double decel = kG * (std::sin(a) + mu * std::cos(a));
  const double t_stop = -v0 / decel;
  const int steps_to_stop = static_cast<int>(t_stop / kDt);
  // While sliding: v(t) = v0 + decel t, exactly (mid-point rule, constant force).
  for (int k = 0; k < steps_to_stop - 1; ++k) {
    ASSERT_TRUE(inc.world.step().converged);
    const double expected = v0 + decel * inc.world.time();
    ASSERT_NEAR(b.velocity[inc.body].x(), expected, 1e-10 * std::abs(v0)) << "step " << k + 1;
  }
  // The stop falls inside a step; the rest of that step is spent sticking.
  for (int k = 0; k < 2000; ++k)
    ASSERT_TRUE(inc.world.step().converged);
  const double stop_distance = v0 * v0 / (2.0 * decel);
  const double x = b.position[inc.body].x();
  std::printf("[launch] stop at x %.12g, expected %.12g\n", x, -stop_distance);
  EXPECT_LT(b.velocity[inc.body].norm(), 1e-12);
  // The step in which the block stops ends at rest instead of at the exact stop time, which
  // shifts the stop by less than decel dt^2.
  EXPECT_NEAR(x, -stop_distance, decel * kDt * kDt);
}

}  // namespace
}  // namespace granular
