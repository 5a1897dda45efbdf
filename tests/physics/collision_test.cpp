// Binary collisions in free space (no walls, no gravity). Contacts are perfectly inelastic
// (no restitution), so a head-on pair ends with the common velocity of its centre of mass, and
// every impulse acts equally and oppositely on the two bodies, so linear momentum is conserved
// to round-off.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ostream>
#include <string>
#include <vector>

#include "engine/world.hpp"
#include "tests/support/momentum.hpp"

namespace granular {
namespace {
using testing::momentum;
using testing::momentum_scale;

Settings free_space(double mu, double dt = 1e-3) {
  Settings s;
  s.time_step = dt;
  s.tolerance = 1e-10;
  s.friction = FrictionTable(mu);
  return s;
}

// Angular momentum about the origin: spins plus the moments of the linear momenta.
double angular_momentum(const World& w) {
  const BodyTable& b = w.bodies();
  double l = 0.0;
  for (BodyId i = 0; i < b.size(); ++i)
    l += b.inertia[i] * b.angular_velocity[i] + b.mass[i] * cross(b.position[i], b.velocity[i]);
  return l;
}

double angular_momentum_scale(const World& w) {
  const BodyTable& b = w.bodies();
  double s = 0.0;
  for (BodyId i = 0; i < b.size(); ++i)
    s += std::abs(b.inertia[i] * b.angular_velocity[i]) +
         b.mass[i] * b.position[i].norm() * b.velocity[i].norm();
  return s;
}

struct HeadOn {
  double d_a, density_a, v_a;
  double d_b, density_b, v_b;
  double mu;
};

void PrintTo(const HeadOn& c, std::ostream* os) {
  *os << "d " << c.d_a << "/" << c.d_b << ", density " << c.density_a << "/" << c.density_b
      << ", v " << c.v_a << "/" << c.v_b << ", mu " << c.mu;
}

class HeadOnCollision : public ::testing::TestWithParam<HeadOn> {};

TEST_P(HeadOnCollision, EndsWithTheCommonVelocityAndConservesMomentum) {
  const HeadOn c = GetParam();
  World w(free_space(c.mu));
  // 1.5 apart surface to surface, on the x axis.
  const BodyId a = w.add_grain(Vec2(-0.75 - 0.5 * c.d_a, 0.0), 0.0, c.d_a, 1.0, 0, c.density_a);
  const BodyId b = w.add_grain(Vec2(0.75 + 0.5 * c.d_b, 0.0), 0.0, c.d_b, 1.0, 0, c.density_b);
  w.set_velocity(a, Vec2(c.v_a, 0.0), 0.0);
  w.set_velocity(b, Vec2(c.v_b, 0.0), 0.0);
  const BodyTable& bt = w.bodies();
  const double ma = bt.mass[a], mb = bt.mass[b];
  const double common = (ma * c.v_a + mb * c.v_b) / (ma + mb);
  const Vec2 p0 = momentum(w);
  const double scale = momentum_scale(w);
  const double closing = c.v_a - c.v_b;

  int impact_steps = 0;
  double worst_p = 0.0, max_overlap = 0.0;
  const int steps = static_cast<int>(3.0 / closing / w.settings().time_step);
  for (int k = 0; k < steps; ++k) {
    const StepReport r = w.step();
    ASSERT_TRUE(r.converged);
    if (r.active_contacts > 0) ++impact_steps;
    worst_p = std::max(worst_p, (momentum(w) - p0).norm() / scale);
    const double dist = bt.position[b].x() - bt.position[a].x();
    max_overlap = std::max(max_overlap, 0.5 * (c.d_a + c.d_b) - dist);
  }
  ASSERT_GE(impact_steps, 1) << "the disks never met";
  const double rel_a = std::abs(bt.velocity[a].x() - common) / std::abs(closing);
  const double rel_b = std::abs(bt.velocity[b].x() - common) / std::abs(closing);
  std::printf(
      "[head-on] momentum rel err %.3g, |va-vc| %.3g, |vb-vc| %.3g (rel to closing "
      "speed), max overlap %.3g\n",
      worst_p, rel_a, rel_b, max_overlap);
  EXPECT_LT(worst_p, 1e-12);
  EXPECT_LT(rel_a, 1e-12);
  EXPECT_LT(rel_b, 1e-12);
  // The contact stays on the line of centres: nothing turns or leaves the x axis.
  for (BodyId i : {a, b}) {
    EXPECT_LT(std::abs(bt.velocity[i].y()), 1e-14);
    EXPECT_LT(std::abs(bt.angular_velocity[i]), 1e-14);
    EXPECT_LT(std::abs(bt.position[i].y()), 1e-14);
  }
  // The gap term lets an open gap close exactly to zero during the impact step; a contact
  // caught already closed (or closing in the first half of the next step, before the
  // mid-step detection) overlaps by at most (1 - theta) dt = dt/2 times the closing speed.
  EXPECT_LE(max_overlap, 0.5 * w.settings().time_step * closing * (1.0 + 1e-9));
}

std::string head_on_name(const ::testing::TestParamInfo<HeadOn>& param) {
  static const char* const kNames[] = {"EqualFrictionless", "UnequalBothMoving",
                                       "UnequalOneAtRest"};
  return kNames[param.index];
}

INSTANTIATE_TEST_SUITE_P(Pairs, HeadOnCollision,
                         ::testing::Values(HeadOn{1.0, 1.0, 1.0, 1.0, 1.0, -1.0, 0.0},
                                           HeadOn{1.0, 1.0, 3.0, 1.5, 2.0, -0.5, 0.4},
                                           HeadOn{0.6, 3.0, 0.0, 1.3, 1.0, -2.0, 0.8}),
                         head_on_name);

// An RCR hitting a disk end-on (single point), and two parallel RCRs meeting broadside (the
// two-point contact): both end with the common velocity, without turning.
TEST(Collision, RcrEndOnAndBroadsideCollisionsAreInelastic) {
  {
    World w(free_space(0.4));
    const BodyId rcr = w.add_grain(Vec2(-2.0, 0.0), 0.0, 1.0, 3.0);
    const BodyId disk = w.add_grain(Vec2(1.0, 0.0), 0.0, 1.0, 1.0);
    w.set_velocity(rcr, Vec2(1.5, 0.0), 0.0);
    const BodyTable& b = w.bodies();
    const double common = b.mass[rcr] * 1.5 / (b.mass[rcr] + b.mass[disk]);
    for (int k = 0; k < 2000; ++k)
      ASSERT_TRUE(w.step().converged);
    EXPECT_NEAR(b.velocity[rcr].x(), common, 1e-12);
    EXPECT_NEAR(b.velocity[disk].x(), common, 1e-12);
    EXPECT_LT(std::abs(b.angular_velocity[rcr]) + std::abs(b.angular_velocity[disk]), 1e-13);
    EXPECT_NEAR(momentum(w).x(), b.mass[rcr] * 1.5, 1e-12 * b.mass[rcr] * 1.5);
  }
  {
    World w(free_space(0.4));
    const BodyId lo = w.add_grain(Vec2(0.0, -1.0), 0.0, 1.0, 3.0);
    const BodyId hi = w.add_grain(Vec2(0.0, 1.0), 0.0, 1.0, 4.0, 0, 0.5);
    w.set_velocity(lo, Vec2(0.0, 1.0), 0.0);
    w.set_velocity(hi, Vec2(0.0, -0.5), 0.0);
    const BodyTable& b = w.bodies();
    const Vec2 p0 = momentum(w);
    const double common = p0.y() / (b.mass[lo] + b.mass[hi]);
    int two_point_steps = 0;
    for (int k = 0; k < 2000; ++k) {
      const StepReport r = w.step();
      ASSERT_TRUE(r.converged);
      if (r.active_contacts == 2) ++two_point_steps;
    }
    EXPECT_GT(two_point_steps, 0);
    EXPECT_NEAR(b.velocity[lo].y(), common, 1e-12);
    EXPECT_NEAR(b.velocity[hi].y(), common, 1e-12);
    EXPECT_LT(std::abs(b.angular_velocity[lo]) + std::abs(b.angular_velocity[hi]), 1e-12);
    EXPECT_LT((momentum(w) - p0).norm(), 1e-12 * momentum_scale(w));
  }
}

// Angular momentum about the origin, spins included. Contacts are detected, and their impulses
// computed, at the mid-step configuration q_m = q + (1 - theta) dt v_start (world.cpp), and the
// step ends at q_m + theta dt v_end: the two drifts are along the velocities they use, so they
// leave m x ^ v unchanged, and each impulse acts at one point on both bodies, so it leaves the
// total unchanged at q_m. L is therefore conserved to round-off through any collision.
// (With detection at the start-of-step configuration instead, an impact step changed L by
// dt/2 (v0_b - v0_a) ^ P, an O(dt) error: 6.9e-4 in the disk-disk case below at dt = 1e-3.)
struct Spinning {
  double d, lambda, density, angle;
  Vec2 at, v;
  double w;
};

struct Oblique {
  Spinning a, b;
  double mu;
};

TEST(Collision, ObliqueFrictionalCollisionsConserveLinearAndAngularMomentumToRoundOff) {
  const Oblique cases[] = {
      // disk-disk, unequal, off-centre, both spinning (the case of the linear momentum test)
      {{1.0, 1.0, 1.0, 0.0, Vec2(-1.5, 0.3), Vec2(2.0, 0.1), 3.0},
       {1.4, 1.0, 2.0, 0.0, Vec2(1.5, -0.3), Vec2(-1.0, 0.0), -1.0},
       0.5},
      // RCR tumbling into a disk
      {{1.0, 3.0, 1.0, 0.4, Vec2(-2.5, 0.5), Vec2(2.0, -0.2), 2.0},
       {0.8, 1.0, 1.5, 0.0, Vec2(1.0, -0.4), Vec2(-0.5, 0.3), 0.0},
       0.8},
      // two RCRs, one crossing the other's end, high friction
      {{1.0, 2.5, 1.0, 1.2, Vec2(-2.0, 1.0), Vec2(1.5, -0.5), -1.0},
       {0.7, 4.0, 2.0, -0.3, Vec2(1.5, -0.8), Vec2(-1.0, 0.6), 1.5},
       1.0},
  };
  int index = 0;
  for (const Oblique& c : cases) {
    World w(free_space(c.mu));
    const BodyId a = w.add_grain(c.a.at, c.a.angle, c.a.d, c.a.lambda, 0, c.a.density);
    const BodyId b = w.add_grain(c.b.at, c.b.angle, c.b.d, c.b.lambda, 0, c.b.density);
    w.set_velocity(a, c.a.v, c.a.w);
    w.set_velocity(b, c.b.v, c.b.w);
    const double l0 = angular_momentum(w);
    const double scale = angular_momentum_scale(w);
    const Vec2 p0 = momentum(w);
    const double p_scale = momentum_scale(w);
    double worst = 0.0, worst_p = 0.0;
    int impact_steps = 0;
    for (int k = 0; k < 3000; ++k) {
      const StepReport r = w.step();
      ASSERT_TRUE(r.converged);
      if (r.active_contacts > 0) ++impact_steps;
      worst = std::max(worst, std::abs(angular_momentum(w) - l0) / scale);
      worst_p = std::max(worst_p, (momentum(w) - p0).norm() / p_scale);
    }
    std::printf("[oblique %d] impact steps %d, angular momentum rel err %.3g, linear %.3g\n", index,
                impact_steps, worst, worst_p);
    EXPECT_GE(impact_steps, 1) << "case " << index;
    EXPECT_LT(worst, 1e-12) << "case " << index;
    EXPECT_LT(worst_p, 1e-12) << "case " << index;
    // A real exchange of spin took place.
    EXPECT_GT(std::abs(w.bodies().angular_velocity[a] - c.a.w) +
                  std::abs(w.bodies().angular_velocity[b] - c.b.w),
              1e-2)
        << "case " << index;
    ++index;
  }
}

}  // namespace
}  // namespace granular
