// The periodic boundary along x: positions wrap into [origin, origin + L), and a contact seen
// across the boundary is the same contact (force, normal, branch) as its copy away from it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "engine/world.hpp"
#include "geometry/period.hpp"

namespace granular {
namespace {

constexpr double kOrigin = -3.0;
constexpr double kLength = 7.0;

Settings periodic_settings() {
  Settings s;
  s.time_step = 1e-3;
  s.tolerance = 1e-10;
  s.period_origin = kOrigin;
  s.period_length = kLength;
  return s;
}

// A lone grain crossing the boundary many times, either way: its x stays in the box, and its
// unwrapped path is the straight line x0 + v t.
TEST(Periodic, FreeGrainWrapsIntoTheBoxAndKeepsItsStraightPath) {
  for (double vx : {23.0, -17.0}) {
    for (double lambda : {1.0, 2.5}) {
      World w(periodic_settings());
      const Vec2 start(kOrigin + kLength - 0.25, 1.0);
      const BodyId g = w.add_grain(start, 0.3, 1.0, lambda);
      w.set_velocity(g, Vec2(vx, 0.5), 0.0);
      const BodyTable& b = w.bodies();
      double unwrapped = start.x();
      double prev = start.x();
      int crossings = 0;
      for (int k = 0; k < 2000; ++k) {
        ASSERT_TRUE(w.step().converged);
        const double x = b.position[g].x();
        ASSERT_GE(x, kOrigin) << "step " << k + 1;
        ASSERT_LT(x, kOrigin + kLength) << "step " << k + 1;
        // The contactor's centre is wrapped the same way.
        const double cx = w.contactors().centre[0].x();
        ASSERT_GE(cx, kOrigin);
        ASSERT_LT(cx, kOrigin + kLength);
        double dx = x - prev;
        if (std::abs(dx) > 0.5 * kLength) {
          ++crossings;
          dx -= std::copysign(kLength, dx);
        }
        unwrapped += dx;
        prev = x;
      }
      const double t = w.time();
      EXPECT_NEAR(unwrapped, start.x() + vx * t, 1e-10) << "vx " << vx;
      EXPECT_NEAR(b.position[g].y(), start.y() + 0.5 * t, 1e-12);
      // |vx| t / L crossings (t = 2): 6 or 4, give or take the start.
      EXPECT_GE(crossings, static_cast<int>(std::abs(vx) * t / kLength));
      EXPECT_LE(crossings, static_cast<int>(std::abs(vx) * t / kLength) + 1);
    }
  }
}

// A grain moving in -x from exactly the origin lands just below origin + L, not at origin - dx.
TEST(Periodic, StepBelowTheOriginWrapsToTheTopOfTheBox) {
  World w(periodic_settings());
  const BodyId g = w.add_grain(Vec2(kOrigin, 0.0), 0.0, 1.0, 1.0);
  w.set_velocity(g, Vec2(-1.0, 0.0), 0.0);
  ASSERT_TRUE(w.step().converged);
  EXPECT_NEAR(w.bodies().position[g].x(), kOrigin + kLength - 1e-3, 1e-12);
}

// --- statics across the boundary -------------------------------------------------------------

// A column of disks (as in statics_test) at a given x, pressed by a top wall free in y. The
// disks' contacts with the walls and with each other are found through the period when the
// column straddles the boundary.
std::vector<double> column_forces(double x) {
  World w(periodic_settings());
  const int n = 4;
  const double force = 3.0;
  w.add_wall(0.0, +1, 1.0);
  for (int i = 0; i < n; ++i)
    w.add_grain(Vec2(x, 0.5 + i), 0.0, 1.0, 1.0);
  const BodyId top = w.add_wall(static_cast<double>(n), -1, 0.5);
  w.set_dof(top, kY, DofMode::Free);
  w.set_force(top, kY, -force);
  for (int k = 0; k < 300; ++k)
    EXPECT_TRUE(w.step().converged);
  std::vector<ContactRecord> rec;
  w.contact_records(rec);
  std::sort(rec.begin(), rec.end(), [](const ContactRecord& a, const ContactRecord& b) {
    return a.point.y() < b.point.y();
  });
  std::vector<double> fn;
  for (const ContactRecord& c : rec) {
    fn.push_back(c.fn);
    EXPECT_NEAR(c.fn, force, 1e-12 * force);
    EXPECT_NEAR(std::abs(c.normal.y()), 1.0, 1e-15);
    EXPECT_LT(std::abs(c.ft), 1e-12 * force);
  }
  // Nothing moved sideways or turned (a wrong arm across the period would spin the disks).
  for (BodyId b = 1; b <= static_cast<BodyId>(n); ++b) {
    EXPECT_LT(w.bodies().velocity[b].norm(), 1e-12);
    EXPECT_LT(std::abs(w.bodies().angular_velocity[b]), 1e-12);
  }
  return fn;
}

TEST(Periodic, ColumnStraddlingTheBoundaryCarriesTheSameForcesAsInside) {
  const std::vector<double> inside = column_forces(kOrigin + 0.5 * kLength);
  ASSERT_EQ(inside.size(), 5u);  // 3 disk-disk, 2 disk-wall
  // Centre just below origin + L, exactly on the boundary, and just above the origin: the
  // disks stick out across the boundary in each case.
  for (double x : {kOrigin + kLength - 0.2, kOrigin + kLength, kOrigin, kOrigin + 0.3}) {
    const std::vector<double> across = column_forces(x);
    ASSERT_EQ(across.size(), inside.size()) << "x " << x;
    for (std::size_t k = 0; k < inside.size(); ++k)
      EXPECT_NEAR(across[k], inside[k], 1e-12 * 3.0) << "x " << x << ", contact " << k;
  }
}

// Two RCRs (lambda 3) stacked flat on the bottom wall under gravity, the upper one shifted by
// 0.3 along x: both are rigid bodies on two supports, so every force follows from force and
// moment balance. Upper pair: its cores overlap over [xb - 0.7, xb + 1], where the two-point
// contact sits, and the upper weight W acts at xb + 0.3, so f(xb - 0.7) = 0.7 W / 1.7 and
// f(xb + 1) = W / 1.7. Lower grain: those two loads and its weight on the supports at xb -+ 1.
std::vector<double> rcr_stack_forces(double xb) {
  Settings s = periodic_settings();
  const double g = 2.0;
  s.gravity = Vec2(0.0, -g);
  World w(s);
  w.add_wall(0.0, +1, 1.0);
  const BodyId lo = w.add_grain(Vec2(xb, 0.5), 0.0, 1.0, 3.0);
  const BodyId hi = w.add_grain(Vec2(xb + 0.3, 1.5), 0.0, 1.0, 3.0);
  for (int k = 0; k < 300; ++k)
    EXPECT_TRUE(w.step().converged);
  const double wl = w.bodies().mass[lo] * g, wh = w.bodies().mass[hi] * g;
  std::vector<ContactRecord> rec;
  w.contact_records(rec);
  EXPECT_EQ(rec.size(), 4u);
  // Wall contacts first, then the pair; each by x relative to the lower grain.
  const Period period{kOrigin, kLength};
  auto rel_x = [&](const ContactRecord& c) { return period.min_image(c.point.x() - xb); };
  std::sort(rec.begin(), rec.end(), [&](const ContactRecord& a, const ContactRecord& b) {
    if ((a.point.y() < 0.5) != (b.point.y() < 0.5)) return a.point.y() < 0.5;
    return rel_x(a) < rel_x(b);
  });
  const double f_up_left = 0.7 * wh / 1.7, f_up_right = wh / 1.7;
  // Moments about the lower grain's right support (x = +1):
  //   R_left * 2 = wl * 1 + f_up_left * 1.7 + f_up_right * 0.
  const double r_left = 0.5 * (wl + 1.7 * f_up_left);
  const double r_right = wl + wh - r_left;
  const double expected[4] = {r_left, r_right, f_up_left, f_up_right};
  const double expected_x[4] = {-1.0, 1.0, -0.7, 1.0};
  std::vector<double> fn;
  for (std::size_t k = 0; k < rec.size() && k < 4; ++k) {
    fn.push_back(rec[k].fn);
    EXPECT_NEAR(rec[k].fn, expected[k], 1e-10 * (wl + wh)) << "xb " << xb << ", contact " << k;
    EXPECT_NEAR(rel_x(rec[k]), expected_x[k], 1e-12) << "xb " << xb << ", contact " << k;
  }
  for (BodyId b : {lo, hi}) {
    EXPECT_LT(w.bodies().velocity[b].norm(), 1e-12);
    EXPECT_LT(std::abs(w.bodies().angular_velocity[b]), 1e-12);
    EXPECT_LT(std::abs(w.bodies().angle[b]), 1e-12);
  }
  return fn;
}

TEST(Periodic, RcrStackAcrossTheBoundaryCarriesTheBalanceForces) {
  const std::vector<double> inside = rcr_stack_forces(kOrigin + 0.5 * kLength);
  ASSERT_EQ(inside.size(), 4u);
  // Lower grain's right end across the boundary; the whole stack across; the upper grain's
  // left contact across.
  for (double xb : {kOrigin + kLength - 0.5, kOrigin + kLength - 0.1, kOrigin + 0.5}) {
    const std::vector<double> across = rcr_stack_forces(xb);
    ASSERT_EQ(across.size(), inside.size());
    for (std::size_t k = 0; k < inside.size(); ++k)
      EXPECT_NEAR(across[k], inside[k], 1e-12 * inside[k]) << "xb " << xb << ", contact " << k;
  }
}

// Two disks touching along a direction `dir` and pressed together by opposite applied forces
// of magnitude F along it; the first at `at`. No gravity, no walls.
struct PressedPair {
  ContactRecord contact;
  Vec2 centre_a, centre_b;
  Vec2 velocity_a, velocity_b;
};

PressedPair press_pair(const Vec2& at, const Vec2& dir, double force) {
  World w(periodic_settings());
  const BodyId a = w.add_grain(at, 0.0, 1.0, 1.0);
  const BodyId b = w.add_grain(at + dir, 0.0, 1.0, 1.0);
  w.set_force(a, kX, force * dir.x());
  w.set_force(a, kY, force * dir.y());
  w.set_force(b, kX, -force * dir.x());
  w.set_force(b, kY, -force * dir.y());
  for (int k = 0; k < 200; ++k)
    EXPECT_TRUE(w.step().converged);
  std::vector<ContactRecord> rec;
  w.contact_records(rec);
  EXPECT_EQ(rec.size(), 1u);
  PressedPair p{rec.empty() ? ContactRecord{} : rec[0], w.bodies().position[a],
                w.bodies().position[b], w.bodies().velocity[a], w.bodies().velocity[b]};
  return p;
}

TEST(Periodic, PairTouchingAcrossTheBoundaryMatchesThePairInside) {
  const double force = 2.0;
  const Period period{kOrigin, kLength};
  for (const Vec2& dir : {Vec2(1.0, 0.0), Vec2(0.6, 0.8), Vec2(0.8, -0.6)}) {
    // Inside: centred on the middle of the box. Across: the contact point sits on x = origin + L
    // (the first disk below it, the second one's centre wrapped to near the origin).
    const Vec2 mid(kOrigin + 0.5 * kLength, 1.0);
    const PressedPair in = press_pair(mid - 0.5 * dir, dir, force);
    const PressedPair ac = press_pair(Vec2(kOrigin + kLength, 1.0) - 0.5 * dir, dir, force);
    ASSERT_LT(ac.centre_b.x(), kOrigin + 1.0) << "the second disk should have wrapped";
    for (const PressedPair* p : {&in, &ac}) {
      EXPECT_NEAR(p->contact.fn, force, 1e-12 * force);
      EXPECT_LT(std::abs(p->contact.ft), 1e-12 * force);
      EXPECT_LT(p->velocity_a.norm() + p->velocity_b.norm(), 1e-12);
    }
    // Same normal (up to the orientation the pair is listed in) and same branch.
    const double s = in.contact.normal.dot(ac.contact.normal) > 0.0 ? 1.0 : -1.0;
    const bool same_order = in.contact.body_a == ac.contact.body_a;
    EXPECT_EQ(s > 0.0, same_order);
    EXPECT_NEAR((in.contact.normal - s * ac.contact.normal).norm(), 0.0, 1e-12);
    EXPECT_NEAR((in.contact.branch - s * ac.contact.branch).norm(), 0.0, 1e-12);
    EXPECT_NEAR(std::abs(in.contact.normal.dot(dir)), 1.0, 1e-12);
    EXPECT_NEAR(in.contact.gap, ac.contact.gap, 1e-12);
    // The contact points differ by the shift of the pair, modulo the period.
    const Vec2 shift = ac.centre_a - in.centre_a;
    const double dxp = period.min_image(ac.contact.point.x() - in.contact.point.x() - shift.x());
    EXPECT_NEAR(dxp, 0.0, 1e-12);
    EXPECT_NEAR(ac.contact.point.y() - in.contact.point.y() - shift.y(), 0.0, 1e-12);
  }
}

// A head-on collision across the boundary ends like the same collision inside the box.
TEST(Periodic, CollisionAcrossTheBoundaryMatchesTheCollisionInside) {
  auto collide = [](double x_first) {
    World w(periodic_settings());
    const BodyId a = w.add_grain(Vec2(x_first, 0.0), 0.0, 1.0, 1.0);
    const BodyId b = w.add_grain(Vec2(x_first + 2.0, 0.2), 0.0, 1.2, 1.0, 0, 2.0);
    w.set_velocity(a, Vec2(1.0, 0.0), 0.0);
    w.set_velocity(b, Vec2(-1.0, 0.0), 0.0);
    int forced = 0;
    for (int k = 0; k < 1500; ++k) {
      const StepReport r = w.step();
      EXPECT_TRUE(r.converged);
      if (r.active_contacts > 0) ++forced;
    }
    EXPECT_GT(forced, 0);
    std::vector<double> v;
    for (BodyId i : {a, b}) {
      v.push_back(w.bodies().velocity[i].x());
      v.push_back(w.bodies().velocity[i].y());
      v.push_back(w.bodies().angular_velocity[i]);
    }
    return v;
  };
  const std::vector<double> inside = collide(kOrigin + 1.0);
  // Across: they meet with the contact point at about origin + L - 0.05, the second disk's
  // centre already wrapped to the bottom of the box.
  const std::vector<double> across = collide(kOrigin + kLength - 1.0);
  for (std::size_t k = 0; k < inside.size(); ++k)
    EXPECT_NEAR(across[k], inside[k], 1e-12);
  // The collision happened (velocities changed, spins from friction of the oblique impact).
  EXPECT_LT(inside[0], 0.9);
  EXPECT_GT(std::abs(inside[2]), 1e-3);
}

}  // namespace
}  // namespace granular
