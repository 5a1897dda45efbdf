// Degenerate contact geometry: grains exactly touching (gap 0), exactly parallel RCR sides (the
// two-point contact, between two RCRs and between an RCR and a wall), grains overlapping at the
// start, coincident centres, and grains exactly on the periodic seam.
//
// Each scene is a small World stepped here, with every step checked (stability_support.hpp):
// a finite state with unit normals and admissible forces, the grains between the walls and
// inside the period, and bounds on the interpenetration and the kinetic energy stated with
// each case.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "engine/narrow_phase.hpp"
#include "tests/stability/stability_support.hpp"

namespace granular {
namespace {

using stability::Bounds;
using stability::Envelope;
using stability::run_checked;
using stability::sized;

constexpr double kPeriod = 10.0;

Settings scene_settings(double gravity) {
  Settings s;
  s.gravity = Vec2(0.0, -gravity);
  s.period_origin = 0.0;
  s.period_length = kPeriod;
  return s;
}

// Sum over the contacts on `body` of the force it takes along +y.
double vertical_force_on(const World& w, BodyId body) {
  std::vector<ContactRecord> rec;
  w.contact_records(rec);
  double f = 0.0;
  for (const ContactRecord& r : rec) {
    const double fy = (r.fn * r.normal + r.ft * perp(r.normal)).y();
    if (r.body_b == body) f += fy;
    if (r.body_a == body) f -= fy;
  }
  return f;
}

double max_speed(const World& w) {
  const BodyTable& b = w.bodies();
  double v = 0.0;
  for (BodyId i = 0; i < b.size(); ++i)
    if (!b.has_wall[i]) v = std::max(v, b.velocity[i].norm());
  return v;
}

// A packing built with every gap exactly 0 (all coordinates are exact in binary): a row of
// disks on the floor, each touching its neighbours (also across the periodic seam), a row of
// RCRs on them (each touching two disks with its flat side and its neighbours cap to cap), and
// disks on top of the RCRs. Under gravity it must stay exactly where it is.
//
// Bounds. The solver holds each closed contact at zero normal velocity to within the NLGS
// velocity error eps, a fraction of the velocity g dt that gravity adds in a step (measured:
// eps < 4e-3 g dt in both scenes here). Speeds: bound 0.1 g dt, kinetic energy M (0.1 g dt)^2
// / 2 (an explosion would be of order M g d). Interpenetration: each step can deepen an overlap
// by at most eps dt ~ 4e-9; the bound 1e-6 dmin allows 250 steps of an error of one sign in a
// row, where the measured maximum (5e-9 dmin) is the same after 2000 and 20000 steps: no
// creep.
constexpr double kRestSpeed = 0.1 * 1.0 * 1e-3;  // 0.1 g dt
Bounds at_rest_bounds(const World& w) {
  return {1e-6, 0.5 * stability::grain_mass(w) * kRestSpeed * kRestSpeed};
}

TEST(DegenerateContacts, ExactlyTouchingStaysAtRest) {
  World w(scene_settings(1.0));
  const BodyId floor = w.add_wall(0.0, +1, 1.0);
  for (int i = 0; i < 10; ++i)
    w.add_grain(Vec2(0.5 + i, 0.5), 0.0, 1.0, 1.0);
  for (int j = 0; j < 5; ++j)
    w.add_grain(Vec2(1.0 + 2 * j, 1.5), 0.0, 1.0, 2.0);  // length 2, core from 0.5 + 2j to 1.5 + 2j
  for (int j = 0; j < 5; ++j)
    w.add_grain(Vec2(1.0 + 2 * j, 2.5), 0.0, 1.0, 1.0);
  w.add_wall(10.0, -1, 1.0);
  const double m = stability::grain_mass(w);

  Envelope env("exactly touching");
  const Bounds bounds = at_rest_bounds(w);
  const std::int64_t steps = sized(2000, 20000);
  EXPECT_TRUE(run_checked(w, steps, bounds, env));
  // Every gap-0 contact was found, and no other: 10 disk-floor, 10 disk-disk (the tenth
  // across the seam), 10 disk-RCR from below (two per RCR), 5 RCR-RCR cap to cap (collinear
  // cores, the fifth across the seam), 5 disk-RCR from above (the top disks are 2 apart).
  EXPECT_EQ(w.contact_count(), 40u);
  EXPECT_LT(max_speed(w), kRestSpeed);
  // The floor carries the whole weight (static: to the NLGS tolerance).
  EXPECT_NEAR(vertical_force_on(w, floor), -m, 1e-3 * m);
  env.print(w, "gap 0 disks and RCRs, g 1, dt 1e-3", bounds);
}

// Exactly parallel RCR sides. An RCR flat on the floor (two points, one per core end), a
// second one exactly on top of it (two-point RCR-RCR contact), a third shifted by a quarter of
// its core (two points at the ends of the shared three quarters), a fourth turned by pi
// (anti-parallel: its axis is (-1, 1.2e-16), parallel to round-off) on the third. All gaps are
// exactly 0.
//
// Bounds as in ExactlyTouchingStaysAtRest (same argument). The stack must not turn: each
// two-point contact balances the moment of the weight above it, so the angles stay at their
// initial values to 1e-9 rad.
TEST(DegenerateContacts, ParallelRcrSidesTwoPointContacts) {
  World w(scene_settings(1.0));
  const BodyId floor = w.add_wall(0.0, +1, 1.0);
  const double lambda = 3.0;  // core length 2
  w.add_grain(Vec2(5.0, 0.5), 0.0, 1.0, lambda);
  w.add_grain(Vec2(5.0, 1.5), 0.0, 1.0, lambda);
  w.add_grain(Vec2(5.5, 2.5), 0.0, 1.0, lambda);
  w.add_grain(Vec2(5.5, 3.5), std::numbers::pi, 1.0, lambda);
  w.add_wall(10.0, -1, 1.0);
  const double m = stability::grain_mass(w);
  std::vector<double> angle0(w.bodies().angle);

  Envelope env("parallel RCR sides");
  const Bounds bounds = at_rest_bounds(w);
  EXPECT_TRUE(run_checked(w, sized(2000, 20000), bounds, env));
  // Two points per parallel pair: floor, 1-2, 2-3 (over the part they share), 3-4; every one
  // loaded (the centre of mass above each contact lies between its two points).
  std::vector<ContactRecord> rec;
  w.contact_records(rec);
  ASSERT_EQ(rec.size(), 8u);
  for (const ContactRecord& r : rec) {
    EXPECT_NE(r.feature, 0) << "contact " << r.a << "-" << r.b << " is a single point";
    EXPECT_GT(r.fn, 0.0) << "contact " << r.a << "-" << r.b << " feature " << int(r.feature);
  }
  for (BodyId i = 0; i < w.bodies().size(); ++i)
    EXPECT_NEAR(w.bodies().angle[i], angle0[i], 1e-9) << "body " << i;
  EXPECT_LT(max_speed(w), kRestSpeed);
  EXPECT_NEAR(vertical_force_on(w, floor), -m, 1e-3 * m);
  env.print(w, "4 stacked parallel RCR lambda 3, g 1, dt 1e-3", bounds);
}

// Overlapping at the start. The scheme never pushes an existing overlap out (docs/engine.md:
// the Signorini condition holds a closed contact at zero normal velocity, so no energy is
// injected), hence grains overlapping at rest stay at rest: their separation velocity is 0,
// where a penalty scheme would throw them apart at about overlap / dt = 200. Grains moving
// apart separate at their own speed; grains moving together stop at the overlap they have.
//
// Scene: a lattice of disks of size 1 spaced 0.8 (every neighbour pair overlaps by 0.2 d), half
// of them at rest, half with random velocities up to 1, no gravity, walls fixed around. Bounds:
//  - kinetic energy: contacts dissipate and nothing else works on the grains, so it never
//    exceeds its initial value KE0 (round-off: 1e-9 relative);
//  - separation velocity: no grain ever moves faster than sqrt(2 KE0 / m) (its speed if it
//    took all the energy; a push-out would give ~200);
//  - interpenetration: the initial 0.2 d plus what a closing contact adds, dt u / 2 = 5e-4 for
//    u <= 1: bound 0.2 + 1e-3.
TEST(DegenerateContacts, OverlappingAtStartNeitherExplodesNorGrows) {
  const int columns = 12, rows = sized(6, 12);
  Settings s = scene_settings(0.0);
  s.period_length = columns * 0.8;
  World w(s);
  w.add_wall(0.0, +1, 1.0);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < columns; ++i) {
      const BodyId b = w.add_grain(Vec2(0.4 + 0.8 * i, 0.5 + 0.8 * j), 0.0, 1.0, 1.0);
      if ((i + j) % 2 == 1) w.set_velocity(b, Vec2(uni(rng), uni(rng)) / std::sqrt(2.0), 0.0);
    }
  w.add_wall(0.5 + 0.8 * (rows - 1) + 0.5, -1, 1.0);  // touching the top row
  double ke0 = 0.0;
  for (BodyId i = 0; i < w.bodies().size(); ++i)
    ke0 += 0.5 * w.bodies().mass[i] * w.bodies().velocity[i].squaredNorm();
  const double m = w.bodies().mass[1];
  const double v_max = std::sqrt(2.0 * ke0 / m);

  Envelope env("overlapping at start");
  const Bounds bounds{0.2 + 1e-3, ke0 * (1.0 + 1e-9)};
  double fastest = 0.0;
  for (std::int64_t k = 0, n = sized(2000, 10000); k < n; ++k) {
    env.observe(w.step());
    ASSERT_TRUE(stability::state_ok(w, bounds)) << "step " << k + 1;
    fastest = std::max(fastest, max_speed(w));
  }
  EXPECT_GE(env.max_penetration, 0.2 - 1e-12);  // the initial overlaps are seen
  EXPECT_LE(fastest, v_max);
  std::printf("[overlap] fastest grain %.3g, bound %.3g\n", fastest, v_max);
  EXPECT_EQ(w.stats().steps_not_converged, 0);
  env.print(w, "disk lattice spaced 0.8 d, random v <= 1 on half, dt 1e-3", bounds);
}

// Grains at rest that overlap (two disks by 0.5 d, a disk and an RCR by 0.3 d), with nothing
// else acting on them: nothing moves, ever (separation velocity and kinetic energy exactly 0).
TEST(DegenerateContacts, OverlappingPairAtRestStaysAtRest) {
  World w(scene_settings(0.0));
  w.add_wall(0.0, +1, 1.0);
  const BodyId a = w.add_grain(Vec2(3.0, 2.0), 0.0, 1.0, 1.0);
  const BodyId b = w.add_grain(Vec2(3.5, 2.0), 0.0, 1.0, 1.0);  // disk-disk, 0.5 d overlap
  const double angle = 0.3, h = 0.75;                           // lambda 2.5
  const BodyId c = w.add_grain(Vec2(6.0, 2.0), angle, 1.0, 2.5);
  // A disk 0.7 from the RCR's core end, across the core: 0.3 d overlap.
  const BodyId d = w.add_grain(Vec2(6.0, 2.0) + h * direction(angle) + 0.7 * perp(direction(angle)),
                               0.0, 1.0, 1.0);
  w.add_wall(5.0, -1, 1.0);
  Envelope env("overlapping pair at rest");
  EXPECT_TRUE(run_checked(w, 1000, Bounds{0.6, 0.0}, env));
  for (BodyId i : {a, b, c, d}) {
    EXPECT_EQ(w.bodies().velocity[i].norm(), 0.0) << "body " << i;
    EXPECT_EQ(w.bodies().angular_velocity[i], 0.0) << "body " << i;
  }
  EXPECT_GE(env.max_penetration, 0.5 - 1e-12);
}

// Coincident centres: the direction between the two centres is undefined, and the narrow
// phase must still hand out a finite unit normal (its fixed pick). First the pair functions on
// exactly coincident capsules, then a scene where such pairs are stepped, at rest and moving
// apart.
TEST(DegenerateContacts, CoincidentCentresGiveFiniteUnitNormals) {
  const Vec2 o(1.25, -0.75);
  const Vec2 x(1.0, 0.0), tilted = direction(0.7);
  const double alert = 0.01;
  auto check = [](int n, const ContactPoint* pts, const char* what) {
    ASSERT_GE(n, 1) << what;
    for (int k = 0; k < n; ++k) {
      EXPECT_TRUE(stability::finite(pts[k].normal) && std::isfinite(pts[k].gap) &&
                  stability::finite(pts[k].point))
          << what << " point " << k;
      EXPECT_NEAR(pts[k].normal.norm(), 1.0, 1e-15) << what << " point " << k;
      EXPECT_LT(pts[k].gap, 0.0) << what << " point " << k;
    }
  };
  ContactPoint pts[2];
  check(collide_disk_disk({o, x, 0.0, 0.5}, {o, x, 0.0, 0.5}, alert, pts), pts, "disk-disk");
  check(collide_disk_disk({o, x, 0.0, 0.5}, {o, x, 0.0, 0.05}, alert, pts), pts,
        "disk-disk, sizes 1 and 0.1");
  check(collide_disk_rcr({o, x, 0.0, 0.5}, {o, tilted, 1.0, 0.5}, alert, pts), pts,
        "disk-RCR, disk on the core's centre");
  check(collide_disk_rcr({o + tilted, x, 0.0, 0.5}, {o, tilted, 1.0, 0.5}, alert, pts), pts,
        "disk-RCR, disk on the core's end");
  check(collide_rcr_rcr({o, tilted, 1.0, 0.5}, {o, tilted, 1.0, 0.5}, alert, pts), pts,
        "RCR-RCR identical");
  check(collide_rcr_rcr({o, tilted, 1.0, 0.5}, {o, -tilted, 1.0, 0.5}, alert, pts), pts,
        "RCR-RCR anti-parallel");
  check(collide_rcr_rcr({o, x, 1.0, 0.5}, {o, tilted, 0.5, 0.25}, alert, pts), pts,
        "RCR-RCR crossing");
  check(collide_rcr_rcr({o, x, 1.0, 0.5}, {o, Vec2(0.0, 1.0), 1.0, 0.5}, alert, pts), pts,
        "RCR-RCR crossing at right angles");

  // Random capsules (disks and RCRs of radius 0.05 to 1.05, core half-lengths 0 to 2) with
  // coincident centres or one centre on the other's core end, with exactly parallel,
  // anti-parallel or random axes, and against a wall line through the centre: every point
  // finite, with a unit normal.
  {
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    int bad = 0, points = 0;
    auto tally = [&](int n, const ContactPoint* p) {
      points += n;
      for (int k = 0; k < n; ++k)
        if (!stability::finite(p[k].normal) || !stability::finite(p[k].point) ||
            !std::isfinite(p[k].gap) || std::abs(p[k].normal.norm() - 1.0) > 1e-15)
          ++bad;
    };
    for (int k = 0; k < 20000; ++k) {
      const Vec2 ua = direction(std::numbers::pi * uni(rng));
      const Vec2 ub = k % 3 == 0 ? ua : k % 3 == 1 ? Vec2(-ua) : direction(3.0 * uni(rng));
      Capsule a{o, ua, uni(rng) < 0.3 ? 0.0 : 2.0 * uni(rng), 0.05 + uni(rng)};
      Capsule b{o, ub, uni(rng) < 0.3 ? 0.0 : 2.0 * uni(rng), 0.05 + uni(rng)};
      if (k % 2 == 1) b.centre = a.centre + a.half_length * a.axis;
      if (a.half_length == 0.0 && b.half_length == 0.0)
        tally(collide_disk_disk(a, b, alert, pts), pts);
      else if (a.half_length == 0.0)
        tally(collide_disk_rcr(a, b, alert, pts), pts);
      else if (b.half_length == 0.0)
        tally(collide_disk_rcr(b, a, alert, pts), pts);
      else
        tally(collide_rcr_rcr(a, b, alert, pts), pts);
      const WallLine wall{a.centre.y(), k % 4 < 2 ? +1 : -1};
      tally(a.half_length == 0.0 ? collide_disk_wall(a, wall, alert, pts)
                                 : collide_rcr_wall(a, wall, alert, pts),
            pts);
    }
    EXPECT_EQ(bad, 0) << "of " << points << " points";
    EXPECT_GE(points, 40000);  // every pair overlaps, every grain crosses its wall line
  }

  // Stepped: pairs at rest stay at rest (no push-out, and a finite normal), and a disk
  // coincident with an RCR's centre, moving along the core (so along the tangent of the
  // fixed normal pick, perp(axis)), slides off it without a force and leaves.
  World w(scene_settings(0.0));
  w.add_wall(0.0, +1, 1.0);
  w.add_grain(Vec2(1.0, 2.0), 0.0, 1.0, 1.0);
  w.add_grain(Vec2(1.0, 2.0), 0.0, 1.0, 1.0);  // disk on disk
  w.add_grain(Vec2(3.0, 2.0), 0.7, 1.0, 3.0);
  w.add_grain(Vec2(3.0, 2.0), 0.0, 0.5, 1.0);  // disk on RCR
  w.add_grain(Vec2(5.5, 2.0), 0.7, 1.0, 3.0);
  w.add_grain(Vec2(5.5, 2.0), 0.7, 1.0, 3.0);  // identical RCRs
  w.add_grain(Vec2(8.0, 2.0), 0.0, 1.0, 2.0);
  const BodyId moving = w.add_grain(Vec2(8.0, 2.0), 0.0, 1.0, 1.0);
  w.set_velocity(moving, Vec2(0.5, 0.0), 0.0);
  w.add_wall(5.0, -1, 1.0);
  Envelope env("coincident centres");
  // Overlaps, relative to dmin = 0.5: the size-1 disks overlap by 1 (2 dmin), the small disk
  // and its RCR by 0.75, the RCRs by 1: bound 2 dmin. Kinetic energy: the moving disk's, which
  // contacts can only dissipate. 3500 steps take the disk 1.75 along: clear of the RCR (their
  // surfaces part at 1.5), short of the pair at x = 1 across the seam.
  const double ke0 = 0.5 * w.bodies().mass[moving] * 0.25;
  const Bounds bounds{2.0 + 1e-9, ke0 * (1.0 + 1e-9)};
  EXPECT_TRUE(run_checked(w, 3500, bounds, env));
  for (BodyId i = 1; i < moving; ++i) {
    EXPECT_EQ(w.bodies().velocity[i].norm(), 0.0) << "body " << i;
    EXPECT_EQ(w.bodies().angular_velocity[i], 0.0) << "body " << i;
  }
  EXPECT_EQ(w.bodies().velocity[moving].x(), 0.5);
  // Left: the three coincident pairs (the identical RCRs with two points).
  EXPECT_EQ(w.contact_count(), 4u);
  env.print(w, "coincident disk/disk, disk/RCR, RCR/RCR, one pair moving apart", bounds);
}

// Grains exactly on the periodic seam. A row of disks on the floor with one centred at x = 0
// exactly (its left half is across the seam, touching the disk at x = 9), a disk added at
// x = L (wrapped to 0 by the first step), one at the largest double below L, an RCR centred on
// the seam, and a disk sent at speed 3 into that RCR across the seam. No gravity, walls fixed.
//
// Checks: positions stay in [0, L); the contacts across the seam are found (the row closes
// across it); kinetic energy never exceeds its initial value (inelastic contacts, no loads);
// interpenetration below dt u / 2 = 1.5e-3 for u = 3: bound 2e-3 dmin (dmin = 1).
TEST(DegenerateContacts, GrainOnThePeriodicSeam) {
  World w(scene_settings(0.0));
  w.add_wall(0.0, +1, 1.0);
  for (int i = 0; i < 10; ++i)
    w.add_grain(Vec2(double(i), 0.5), 0.0, 1.0, 1.0);  // x = 0 on the seam, gaps 0
  w.add_grain(Vec2(kPeriod, 2.0), 0.0, 1.0, 1.0);
  w.add_grain(Vec2(std::nextafter(kPeriod, 0.0), 3.5), 0.0, 1.0, 1.0);
  const BodyId rcr = w.add_grain(Vec2(0.0, 5.0), 0.0, 1.0, 3.0);  // core -1 to 1, across the seam
  const BodyId shot = w.add_grain(Vec2(5.0, 5.0), 0.0, 1.0, 1.0);
  w.set_velocity(shot, Vec2(3.0, 0.0), 0.0);
  w.add_wall(7.0, -1, 1.0);
  const double ke0 = 0.5 * w.bodies().mass[shot] * 9.0;
  const Bounds bounds{2e-3, ke0 * (1.0 + 1e-9)};
  Envelope env("periodic seam");
  int across = 0;
  const std::int64_t steps = sized(4000, 20000);
  std::vector<ContactRecord> rec;
  for (std::int64_t s = 0; s < steps; ++s) {
    env.observe(w.step());
    ASSERT_TRUE(stability::state_ok(w, bounds));
    w.contact_records(rec);
    for (const ContactRecord& r : rec)
      if (r.branch.x() != 0.0 &&
          std::abs(w.contactors().centre[r.b].x() - w.contactors().centre[r.a].x()) > 0.5 * kPeriod)
        ++across;
  }
  // The row closes across the seam at every step.
  EXPECT_GE(across, steps);
  // The shot hit the RCR across the seam (perfectly inelastic: they move on together at the
  // speed that conserves momentum, 3 m_disk / (m_disk + m_rcr) = 0.66).
  const double v = 3.0 * w.bodies().mass[shot] / (w.bodies().mass[shot] + w.bodies().mass[rcr]);
  EXPECT_NEAR(w.bodies().velocity[rcr].x(), v, 1e-3 * v);
  EXPECT_NEAR(w.bodies().velocity[shot].x(), v, 1e-3 * v);
  env.print(w, "disks and an RCR on the seam x = 0 = L, a disk shot across it at 3", bounds);
}

// A period that shrinks until a grain is no longer narrower than half of it (what a barostat
// compression of a small sample of long grains can do: docs/accuracy.md) ends the run with an
// error naming the grain and the period, not with missed contacts; the state up to that step
// is finite. A period driven to zero is refused the same way.
TEST(DegenerateContacts, PeriodShrinkingBelowTwiceAGrainEndsWithAClearError) {
  World w(scene_settings(0.0));
  w.add_wall(0.0, +1, 1.0);
  w.add_grain(Vec2(5.0, 1.0), 0.0, 1.0, 4.0);  // 4 long, lying flat: needs a period above 8
  w.add_wall(3.0, -1, 1.0);
  w.set_period_rate(-1.0);  // 10 -> 8 in 2 time units
  std::string error;
  std::int64_t steps = 0;
  try {
    for (; steps < 3000; ++steps) {
      w.step();
      ASSERT_TRUE(stability::state_is_finite(w));
    }
  } catch (const std::invalid_argument& e) {
    error = e.what();
  }
  EXPECT_NE(error.find("not narrower than half the period"), std::string::npos) << error;
  // It stopped once the grain's box (4 plus the alert and skin margins, 4.11) was no longer
  // narrower than half the period, after (10 - 2 * 4.11) / 1 = 1.78 time units, at the next
  // rebuild of the candidates: they are rebuilt when the period has changed by the skin (0.1)
  // since the last one, so within 0.1 time units.
  EXPECT_GE(double(steps) * 1e-3, 1.78);
  EXPECT_LE(double(steps) * 1e-3, 1.88);

  World z(scene_settings(0.0));
  z.add_wall(0.0, +1, 1.0);
  z.add_grain(Vec2(5.0, 1.0), 0.0, 0.1, 1.0);
  z.add_wall(3.0, -1, 1.0);
  z.set_period_rate(-1e4);  // 10 -> 0 at the end of the first step (5 at its middle)
  try {
    z.step();
    ADD_FAILURE() << "a period driven to zero was accepted: length " << z.period_length();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("period length"), std::string::npos) << e.what();
  }
  // Refused before anything moved.
  EXPECT_EQ(z.stats().steps, 0);
  EXPECT_EQ(z.period_length(), kPeriod);
  EXPECT_EQ(z.bodies().position[1], Vec2(5.0, 1.0));
}

}  // namespace
}  // namespace granular
