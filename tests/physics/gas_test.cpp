// A free granular gas: disks and RCRs with random velocities and spins in a box periodic in x,
// with no walls and no gravity (y is unbounded; the gas just spreads). Contacts are perfectly
// inelastic with Coulomb friction, so:
//  - kinetic energy never increases from one step to the next (each converged step dissipates:
//    rn un = 0 and rt ut <= 0 at every contact), and stays exactly constant in steps without
//    contact forces;
//  - total linear momentum is conserved to round-off (impulses act in equal and opposite pairs,
//    also across the periodic boundary).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

#include "engine/world.hpp"
#include "tests/support/momentum.hpp"

namespace granular {
namespace {
using testing::momentum;
using testing::momentum_scale;

constexpr int kColumns = 10, kRows = 20;  // 200 grains
constexpr double kCell = 3.2;             // longest grain: d 1.2, lambda 2.5, length 3.0

World make_gas(std::uint64_t seed, double tolerance) {
  Settings s;
  s.time_step = 1e-3;
  s.tolerance = tolerance;
  s.friction = FrictionTable(0.4);
  s.period_origin = -5.0;
  s.period_length = kColumns * kCell;
  World w(s);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (int j = 0; j < kRows; ++j) {
    for (int i = 0; i < kColumns; ++i) {
      const double d = 0.8 + 0.4 * uni(rng);
      const double lambda = (i + j) % 2 == 0 ? 1.0 : 1.5 + uni(rng);  // half disks, half RCRs
      const Vec2 at(s.period_origin + (i + 0.5) * kCell, (j + 0.5) * kCell);
      const BodyId b = w.add_grain(at, std::numbers::pi * uni(rng), d, lambda);
      w.set_velocity(b, 3.0 * Vec2(2.0 * uni(rng) - 1.0, 2.0 * uni(rng) - 1.0),
                     2.0 * uni(rng) - 1.0);
    }
  }
  return w;
}

double kinetic_energy(const World& w) {
  const BodyTable& b = w.bodies();
  double e = 0.0;
  for (BodyId i = 0; i < b.size(); ++i)
    e += 0.5 * (b.mass[i] * b.velocity[i].squaredNorm() +
                b.inertia[i] * b.angular_velocity[i] * b.angular_velocity[i]);
  return e;
}

void run_gas(double tolerance) {
  World w = make_gas(7, tolerance);
  ASSERT_EQ(w.bodies().size(), static_cast<std::size_t>(kColumns * kRows));
  ASSERT_TRUE(w.has_rcr());
  const Vec2 p0 = momentum(w);
  const double p_scale = momentum_scale(w);
  const double e0 = kinetic_energy(w);
  const double origin = w.settings().period_origin, length = w.settings().period_length;
  double prev = e0, worst_rise = 0.0, worst_p = 0.0;
  int steps_with_forces = 0, free_steps = 0, max_active = 0, across_period = 0;
  std::vector<ContactRecord> rec;
  for (int k = 0; k < 2000; ++k) {
    const StepReport r = w.step();
    ASSERT_TRUE(r.converged) << "step " << r.step;
    if (r.active_contacts > 0) {
      ++steps_with_forces;
      max_active = std::max(max_active, r.active_contacts);
      w.contact_records(rec);
      const ContactorTable& c = w.contactors();
      for (const ContactRecord& cr : rec) {
        // A pair seen through the period: its branch differs from the plain centre difference.
        const double plain = c.centre[cr.b].x() - c.centre[cr.a].x();
        if (cr.fn > 0.0 && std::abs(cr.branch.x() - plain) > 0.5 * length) ++across_period;
      }
    } else {
      ++free_steps;
      // Free flight leaves every velocity untouched.
      ASSERT_EQ(r.kinetic_energy, prev) << "step " << r.step;
    }
    const double rise = (r.kinetic_energy - prev) / prev;
    worst_rise = std::max(worst_rise, rise);
    ASSERT_LE(rise, 1e-12) << "kinetic energy rose at step " << r.step;
    prev = r.kinetic_energy;
    worst_p = std::max(worst_p, (momentum(w) - p0).norm() / p_scale);
  }
  for (const Vec2& x : w.bodies().position) {
    ASSERT_GE(x.x(), origin);
    ASSERT_LT(x.x(), origin + length);
  }
  std::printf(
      "[gas tol=%g] E %.6g -> %.6g, worst step rise %.3g, momentum rel err %.3g, steps "
      "with forces %d (max %d active), free steps %d, forces across the period %d\n",
      tolerance, e0, prev, worst_rise, worst_p, steps_with_forces, max_active, free_steps,
      across_period);
  // The reported energy is the kinetic energy of the grains (there are no walls here).
  EXPECT_NEAR(prev, kinetic_energy(w), 1e-14 * e0);
  EXPECT_LT(worst_p, 1e-12);
  // Collisions did happen, many of them, and dissipated a good part of the energy.
  EXPECT_GT(steps_with_forces, 500);
  EXPECT_GT(across_period, 0);
  EXPECT_LT(prev, 0.9 * e0);
}

TEST(Gas, EnergyNeverRisesAndMomentumIsConservedTightTolerance) {
  run_gas(1e-10);
}

// The default tolerance of the studies: still no rise beyond round-off.
TEST(Gas, EnergyNeverRisesAndMomentumIsConservedDefaultTolerance) {
  run_gas(1.666e-4);
}

}  // namespace
}  // namespace granular
