// Packings far from the study's: a very loose, gas-like one (few contacts, fast grains), and a
// single huge grain among many small ones. (The very dense packing, compressed at high
// pressure, is a protocol run: protocol_extremes_test.cpp.)
//
// Every step is checked (stability_support.hpp): finite state and admissible forces, grains
// between the walls and inside the period, interpenetration and kinetic energy bounded.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <sstream>
#include <vector>

#include "protocol/deposition.hpp"
#include "protocol/sample.hpp"
#include "tests/stability/stability_support.hpp"

namespace granular {
namespace {

using stability::Bounds;
using stability::Envelope;
using stability::sized;

// A granular gas at solid fraction ~0.08 between two fixed walls, periodic in x: disks and RCRs
// (d 0.5 to 1.5, lambda 1 to 3) on a loose grid, with random velocities up to 2 and spins up to
// 1, no gravity, friction 0.4.
//
// Bounds.
//  - Kinetic energy: contacts are perfectly inelastic and frictional and the walls are fixed,
//    so it can only fall; it never exceeds its initial value (round-off: 1e-9 relative).
//  - Interpenetration: a contact found at mid-step closes at most by the relative speed u of
//    the two surface points over the first half step, (1 - theta) dt u, and is then held. With
//    u_max = 2 max(|v| + |w| R) over the grains (R the reach of the grain from its centre),
//    the bound is twice (1 - theta) dt u_max / dmin: the factor 2 covers the change of contact
//    geometry of turning RCRs from one step to the next.
//  - Gas-like: fewer than 0.2 contact points per grain on average, and collisions happen.
TEST(PackingExtremes, VeryLooseGas) {
  const int columns = sized(20, 60), rows = sized(20, 60);
  const double cell = 4.0;  // grain areas 0.2-5, cell area 16: solid fraction ~0.08
  Settings s;
  s.period_length = columns * cell;
  s.friction = FrictionTable(0.4);
  World w(s);
  w.add_wall(0.0, +1, 1.0);
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  double u_max = 0.0, area = 0.0;
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < columns; ++i) {
      const double d = 0.5 + uni(rng);
      const double lambda = (i + j) % 2 == 0 ? 1.0 : 1.0 + 2.0 * uni(rng);
      const BodyId b = w.add_grain(Vec2((i + 0.5) * cell, (j + 0.5) * cell),
                                   std::numbers::pi * uni(rng), d, lambda);
      const Vec2 v = Vec2(2.0 * uni(rng) - 1.0, 2.0 * uni(rng) - 1.0) * std::sqrt(2.0);
      const double spin = 2.0 * uni(rng) - 1.0;
      w.set_velocity(b, v, spin);
      u_max = std::max(u_max, 2.0 * (v.norm() + std::abs(spin) * 0.5 * lambda * d));
      area += rcr_area(d, lambda);
    }
  w.add_wall(rows * cell, -1, 1.0);
  const double ke0 = w.step().kinetic_energy;  // energy after a first (contact-free) step
  Bounds bounds;
  bounds.penetration = 2.0 * 0.5 * s.time_step * u_max / w.dmin();
  bounds.kinetic = ke0 * (1.0 + 1e-9);

  Envelope env("very loose gas");
  const std::int64_t steps = sized(4000, 20000);
  double contacts = 0.0;
  std::int64_t with_forces = 0;
  for (std::int64_t k = 0; k < steps; ++k) {
    const StepReport r = w.step();
    env.observe(r);
    ASSERT_TRUE(stability::state_ok(w, bounds)) << "step " << r.step;
    contacts += r.contacts;
    if (r.active_contacts > 0) ++with_forces;
  }
  const double per_grain = contacts / double(steps) / double(columns * rows);
  std::printf("[gas] solid fraction %.3f, contact points per grain %.4f, steps with forces %lld\n",
              area / (s.period_length * rows * cell), per_grain, (long long)with_forces);
  EXPECT_LT(per_grain, 0.2);
  EXPECT_GT(with_forces, steps / 10);
  EXPECT_LT(w.last_report().kinetic_energy, ke0);  // it dissipated
  std::ostringstream o;
  o << columns * rows << " grains, solid fraction ~0.08, |v| <= 2, dt 1e-3";
  env.print(w, o.str(), bounds);
}

// One huge disk among small disks and RCRs (d 0.8 to 1.2, lambda 1 to 2): size ratio 12.5 to
// the smallest (31 at full size), mass ratio ~70 (~450) to a typical grain. Deposited
// (deposition.hpp), compressed by the top wall under P = 1 with the period fixed, then sheared
// by the top wall moving at v = I h with I = 1e-2 (no grains glued: the walls' friction drags).
//
// Bounds: interpenetration 0.05 dmin (the argument of protocol_extremes_test.cpp: a closing
// overlap of dt u / 2 = 1e-3 for u ~ 1 is 1.25e-3 dmin here); kinetic energy P V0 +
// M v_w^2 / 2 (stability_support.hpp, ShearWatch).
TEST(PackingExtremes, SingleHugeGrainAmongSmallOnes) {
  const int small = sized(300, 2000);
  const double huge = sized(10.0, 25.0);
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::vector<GrainDraw> grains;
  for (int i = 0; i < small; ++i)
    grains.push_back({0.8 + 0.4 * uni(rng), i % 2 == 0 ? 1.0 : 1.0 + uni(rng)});
  grains.push_back({huge, 1.0});
  const double period = suggested_period(grains);
  const Deposit dep = deposit_grains(grains, period, 29);

  Settings s;
  s.time_step = 2e-3;
  s.period_length = dep.period;
  s.friction = FrictionTable(0.4);
  World w(s);
  double area = 0.0;
  for (const PlacedGrain& g : dep.grains)
    area += rcr_area(g.d, g.lambda);
  const double wall_mass = area / std::max(dep.height, 1.0);  // about one layer of grains
  w.add_wall(0.0, +1, wall_mass);
  for (const PlacedGrain& g : dep.grains)
    w.add_grain(g.position, g.angle, g.d, g.lambda);
  const BodyId big = static_cast<BodyId>(w.bodies().size() - 1);
  const double top_level = dep.height + 0.01;
  const BodyId top = w.add_wall(top_level, -1, wall_mass);
  const double P = 1.0;
  w.set_dof(top, kY, DofMode::Free);
  w.set_force(top, kY, -P * dep.period);

  Bounds bounds;
  bounds.penetration = 0.05;
  bounds.kinetic = P * dep.period * top_level;
  Envelope env("single huge grain");
  EXPECT_TRUE(stability::run_checked(w, sized(2000, 8000), bounds, env));
  const double h = w.bodies().position[top].y();
  const double vw = 1e-2 * h;
  w.set_dof(top, kX, DofMode::Imposed, vw);
  bounds.kinetic += 0.5 * stability::grain_mass(w) * vw * vw;
  const std::int64_t shear_steps = sized(1000, 4000);  // strain 0.02 (0.08)
  EXPECT_TRUE(stability::run_checked(w, shear_steps, bounds, env));
  // The huge grain is still among the others, carried by contacts.
  int on_big = 0;
  std::vector<ContactRecord> rec;
  w.contact_records(rec);
  for (const ContactRecord& r : rec)
    if ((r.body_a == big || r.body_b == big) && r.fn > 0.0) ++on_big;
  EXPECT_GT(on_big, 2);
  std::ostringstream o;
  o << small << " small (d 0.8-1.2, lambda 1-2) + 1 disk d " << huge << ", P 1, dt 2e-3, "
    << "then strain " << vw * double(shear_steps) * s.time_step / h << " at I 1e-2";
  env.print(w, o.str(), bounds);
}

}  // namespace
}  // namespace granular
