#include "engine/neighbour_list.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <set>
#include <tuple>
#include <utility>
#include <vector>

#include "engine/box_scene.hpp"
#include "engine/world.hpp"

namespace granular {
namespace {

// --- NeighbourList on hand-built tables ---------------------------------------------------------

struct Tables {
  ContactorTable c;
  BodyTable b;
};

void add_body(Tables& t, bool movable) {
  t.b.position.push_back(Vec2::Zero());
  t.b.angle.push_back(0.0);
  t.b.velocity.push_back(Vec2::Zero());
  t.b.angular_velocity.push_back(0.0);
  t.b.mass.push_back(1.0);
  t.b.inertia.push_back(1.0);
  const DofMode m = movable ? DofMode::Free : DofMode::Imposed;
  t.b.mode.push_back({m, m, m});
  t.b.imposed.push_back({0.0, 0.0, 0.0});
  t.b.force.push_back({0.0, 0.0, 0.0});
  t.b.has_wall.push_back(0);
  t.b.absorbed.push_back(0);
}

// A contactor on body `body`, already posed in the world (the table's pose fields).
void add_contactor(Tables& t, ShapeKind kind, BodyId body, const Vec2& centre, double angle,
                   double radius, double half_length, int side = 0) {
  t.c.kind.push_back(kind);
  t.c.radius.push_back(radius);
  t.c.half_length.push_back(half_length);
  t.c.offset.push_back(Vec2::Zero());
  t.c.angle_offset.push_back(0.0);
  t.c.material.push_back(0);
  t.c.wall_side.push_back(side);
  t.c.body.push_back(body);
  t.c.origin.push_back(body);
  t.c.centre.push_back(centre);
  t.c.axis.push_back(kind == ShapeKind::Rcr ? direction(angle) : Vec2(1.0, 0.0));
  t.c.lever.push_back(Vec2::Zero());
}

// Surface distance of two capsules (exact segment-segment distance minus the radii), by
// dense sampling of one core against the exact point-segment distance to the other.
double point_segment(const Vec2& p, const Vec2& c, const Vec2& axis, double h) {
  const double s = std::clamp((p - c).dot(axis), -h, h);
  return (p - (c + s * axis)).norm();
}

double capsule_distance(const ContactorTable& c, std::size_t i, std::size_t j, const Period& p) {
  Vec2 cj = c.centre[j];
  cj.x() = c.centre[i].x() + p.min_image(cj.x() - c.centre[i].x());
  double best = 1e300;
  const int n = 200;
  for (int k = 0; k <= n; ++k) {
    const double s = c.half_length[i] * (2.0 * k / n - 1.0);
    best =
        std::min(best, point_segment(c.centre[i] + s * c.axis[i], cj, c.axis[j], c.half_length[j]));
  }
  return best - c.radius[i] - c.radius[j];
}

// 300 grains (disks and RCRs) in a periodic box between two walls, plus a fixed grain and a
// two-contactor body.
Tables random_tables(std::uint64_t seed, Period& period) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Tables t;
  period = Period{-2.0, 30.0};
  add_body(t, false);  // 0: bottom wall
  add_contactor(t, ShapeKind::Wall, 0, Vec2(-2.0, 0.0), 0.0, 0.0, 0.0, +1);
  add_body(t, true);  // 1: top wall, movable
  add_contactor(t, ShapeKind::Wall, 1, Vec2(-2.0, 20.0), 0.0, 0.0, 0.0, -1);
  for (int i = 0; i < 300; ++i) {
    const bool movable = i != 7;
    add_body(t, movable);
    const BodyId b = static_cast<BodyId>(t.b.size() - 1);
    const double d = 0.5 + u(rng);
    const bool rcr = u(rng) < 0.6;
    const double h = rcr ? 0.5 * d * 2.0 * u(rng) : 0.0;
    const Vec2 c(period.origin + period.length * u(rng), 0.2 + 19.6 * u(rng));
    add_contactor(t, rcr ? ShapeKind::Rcr : ShapeKind::Disk, b, c, 3.2 * u(rng), 0.5 * d, h);
    if (i == 11) {  // a second contactor on the same body
      add_contactor(t, ShapeKind::Disk, b, c + Vec2(0.3, 0.0), 0.0, 0.4, 0.0);
    }
  }
  return t;
}

TEST(NeighbourList, PairsCoverEveryCloseInteractingPair) {
  Period period;
  Tables t = random_tables(3, period);
  NeighbourList nl;
  const double alert = 0.01, skin = 0.1;
  ASSERT_TRUE(nl.update(t.c, t.b, period, alert, skin, false));
  EXPECT_EQ(nl.rebuilds(), 1);
  const auto& pairs = nl.pairs();
  std::set<std::pair<ContactorId, ContactorId>> listed;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const CandidatePair& p = pairs[k];
    // Narrow-phase order: kind(a) <= kind(b), and a < b for equal kinds.
    EXPECT_TRUE(t.c.kind[p.a] < t.c.kind[p.b] || (t.c.kind[p.a] == t.c.kind[p.b] && p.a < p.b));
    // Sorted by (min, max), no duplicates.
    const auto key = std::make_pair(std::min(p.a, p.b), std::max(p.a, p.b));
    if (k > 0) {
      const CandidatePair& q = pairs[k - 1];
      EXPECT_LT(std::make_pair(std::min(q.a, q.b), std::max(q.a, q.b)), key);
    }
    listed.insert(key);
    // Never two contactors of one body, nor two immovable bodies.
    EXPECT_NE(t.c.body[p.a], t.c.body[p.b]);
    EXPECT_TRUE(t.b.movable(t.c.body[p.a]) || t.b.movable(t.c.body[p.b]));
  }
  // Every pair closer than alert + skin is listed (walls: distance of the lowest/highest point).
  int close = 0;
  for (std::size_t i = 0; i < t.c.size(); ++i) {
    for (std::size_t j = i + 1; j < t.c.size(); ++j) {
      if (t.c.body[i] == t.c.body[j]) continue;
      if (!t.b.movable(t.c.body[i]) && !t.b.movable(t.c.body[j])) continue;
      double dist;
      if (t.c.kind[i] == ShapeKind::Wall && t.c.kind[j] == ShapeKind::Wall) continue;
      if (t.c.kind[i] == ShapeKind::Wall || t.c.kind[j] == ShapeKind::Wall) {
        const std::size_t w = t.c.kind[i] == ShapeKind::Wall ? i : j, g = i + j - w;
        const double reach = std::abs(t.c.axis[g].y()) * t.c.half_length[g] + t.c.radius[g];
        dist = t.c.wall_side[w] > 0 ? t.c.centre[g].y() - reach - t.c.centre[w].y()
                                    : t.c.centre[w].y() - t.c.centre[g].y() - reach;
      } else {
        dist = capsule_distance(t.c, i, j, period);
      }
      if (dist < alert + skin) {
        ++close;
        EXPECT_TRUE(listed.count({static_cast<ContactorId>(i), static_cast<ContactorId>(j)}))
            << i << " " << j << " at " << dist;
      }
    }
  }
  EXPECT_GT(close, 50);
}

TEST(NeighbourList, ReusedUntilSomethingMovesHalfTheSkin) {
  Period period;
  Tables t = random_tables(5, period);
  NeighbourList nl;
  const double alert = 0.01, skin = 0.2;
  ASSERT_TRUE(nl.update(t.c, t.b, period, alert, skin, false));
  EXPECT_FALSE(nl.update(t.c, t.b, period, alert, skin, false));  // nothing moved
  const Vec2 c0 = t.c.centre[20];
  // Moves below skin / 2 (including across the periodic boundary, by the minimum image).
  t.c.centre[20] = c0 + Vec2(0.06, 0.07);  // |d| = 0.092
  EXPECT_FALSE(nl.update(t.c, t.b, period, alert, skin, false));
  t.c.centre[21].x() += period.length;  // the same place, another image
  EXPECT_FALSE(nl.update(t.c, t.b, period, alert, skin, false));
  // A wall may slide along x freely, only y counts.
  t.c.centre[0].x() += 5.0;
  EXPECT_FALSE(nl.update(t.c, t.b, period, alert, skin, false));
  t.c.centre[1].y() -= 0.099;
  EXPECT_FALSE(nl.update(t.c, t.b, period, alert, skin, false));
  EXPECT_EQ(nl.rebuilds(), 1);
  // Just over skin / 2: rebuild.
  t.c.centre[20] = c0 + Vec2(0.1001, 0.0);
  EXPECT_TRUE(nl.update(t.c, t.b, period, alert, skin, false));
  EXPECT_EQ(nl.rebuilds(), 2);
  EXPECT_FALSE(nl.update(t.c, t.b, period, alert, skin, false));
  // Rotation of an RCR core: its ends move by h |axis change|.
  std::size_t r = 2;
  while (!(t.c.kind[r] == ShapeKind::Rcr && t.c.half_length[r] > 0.3))
    ++r;
  const double h = t.c.half_length[r];
  const double a0 = std::atan2(t.c.axis[r].y(), t.c.axis[r].x());
  const double small = 2.0 * std::asin(0.045 / h);  // chord h * 2 sin(da / 2) = 0.09
  t.c.axis[r] = direction(a0 + small);
  EXPECT_FALSE(nl.update(t.c, t.b, period, alert, skin, false));
  const double large = 2.0 * std::asin(0.051 / h);  // 0.102 > skin / 2
  t.c.axis[r] = direction(a0 + large);
  EXPECT_TRUE(nl.update(t.c, t.b, period, alert, skin, false));
  // A change of period, or a forced update, rebuilds.
  EXPECT_TRUE(nl.update(t.c, t.b, Period{period.origin, period.length + 1.0}, alert, skin, false));
  EXPECT_TRUE(nl.update(t.c, t.b, Period{period.origin, period.length + 1.0}, alert, skin, true));
  EXPECT_TRUE(nl.update(t.c, t.b, period, alert, skin, false));  // back to the first period
  EXPECT_FALSE(nl.update(t.c, t.b, period, alert, skin, false));
  EXPECT_EQ(nl.rebuilds(), 6);
}

TEST(NeighbourList, ZeroSkinRebuildsEveryTime) {
  Period period;
  Tables t = random_tables(9, period);
  NeighbourList nl;
  for (int i = 0; i < 5; ++i)
    EXPECT_TRUE(nl.update(t.c, t.b, period, 0.01, 0.0, false));
  EXPECT_EQ(nl.rebuilds(), 5);
}

// --- Reuse across steps in a moving dense scene ----------------------------------------------

BoxScene make_scene(double skin) {
  BoxSceneOptions o;
  o.grains = 200;
  o.seed = 11;
  Settings s;
  s.time_step = 2e-3;
  s.neighbour_skin = skin;
  s.max_iterations = 400;  // a step that does not converge is still deterministic
  BoxScene scene = build_box_scene(o, s);
  // Set the grains moving, so the contacts change from the first step on.
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  World& w = scene.world;
  for (BodyId b = 0; b < w.bodies().size(); ++b) {
    if (w.bodies().has_wall[b]) continue;
    w.set_velocity(b, Vec2(0.8 * u(rng), 0.8 * u(rng)), 2.0 * u(rng));
  }
  return scene;
}

bool same_bits(double x, double y) {
  return std::memcmp(&x, &y, sizeof(double)) == 0;
}

TEST(NeighbourList, ReuseAcrossStepsFindsExactlyTheContactsOfAFreshRebuild) {
  BoxScene fresh = make_scene(0.0);
  BoxScene reused = make_scene(Settings{}.neighbour_skin);
  World& wf = fresh.world;
  World& wr = reused.world;
  const int compress = 150, shear = 150, steps = compress + shear;
  std::vector<ContactRecord> cf, cr;
  std::set<std::tuple<ContactorId, ContactorId, int>> keys, previous_keys;
  int reused_steps_with_new_contacts = 0, reused_steps = 0;
  std::size_t max_contacts = 0;
  for (int step = 1; step <= steps; ++step) {
    if (step == compress + 1) {
      wf.set_dof(fresh.top, kX, DofMode::Imposed, 1.0);
      wr.set_dof(reused.top, kX, DofMode::Imposed, 1.0);
    }
    const StepReport rf = wf.step();
    const StepReport rr = wr.step();
    ASSERT_TRUE(rf.neighbour_rebuild) << "step " << step;
    wf.contact_records(cf);
    wr.contact_records(cr);
    ASSERT_EQ(cf.size(), cr.size()) << "step " << step;
    max_contacts = std::max(max_contacts, cf.size());
    keys.clear();
    for (std::size_t k = 0; k < cf.size(); ++k) {
      ASSERT_EQ(cf[k].a, cr[k].a) << "step " << step << " contact " << k;
      ASSERT_EQ(cf[k].b, cr[k].b) << "step " << step << " contact " << k;
      ASSERT_EQ(cf[k].feature, cr[k].feature) << "step " << step << " contact " << k;
      ASSERT_TRUE(same_bits(cf[k].gap, cr[k].gap)) << "step " << step << " contact " << k;
      ASSERT_TRUE(same_bits(cf[k].fn, cr[k].fn)) << "step " << step << " contact " << k;
      ASSERT_TRUE(same_bits(cf[k].ft, cr[k].ft)) << "step " << step << " contact " << k;
      keys.insert({std::min(cf[k].a, cf[k].b), std::max(cf[k].a, cf[k].b), cf[k].feature});
    }
    if (!rr.neighbour_rebuild) {
      ++reused_steps;
      if (keys != previous_keys) ++reused_steps_with_new_contacts;
    }
    previous_keys.swap(keys);
    ASSERT_EQ(rf.iterations, rr.iterations) << "step " << step;
    ASSERT_TRUE(same_bits(rf.residual, rr.residual)) << "step " << step;
  }
  // Trajectories: bit-identical.
  const BodyTable& bf = wf.bodies();
  const BodyTable& br = wr.bodies();
  ASSERT_EQ(bf.size(), br.size());
  for (BodyId b = 0; b < bf.size(); ++b) {
    EXPECT_TRUE(same_bits(bf.position[b].x(), br.position[b].x())) << b;
    EXPECT_TRUE(same_bits(bf.position[b].y(), br.position[b].y())) << b;
    EXPECT_TRUE(same_bits(bf.angle[b], br.angle[b])) << b;
    EXPECT_TRUE(same_bits(bf.velocity[b].x(), br.velocity[b].x())) << b;
    EXPECT_TRUE(same_bits(bf.velocity[b].y(), br.velocity[b].y())) << b;
    EXPECT_TRUE(same_bits(bf.angular_velocity[b], br.angular_velocity[b])) << b;
  }
  // The scene was dense and moving: many contacts, and the list was reused on steps whose
  // contacts changed (so the skin, not luck, is what kept them identical).
  EXPECT_GT(max_contacts, 100u);  // 250 with this seed
  EXPECT_GT(reused_steps_with_new_contacts, 20);
  // Rebuild counts: every step without skin, far fewer with the default skin (but more than the
  // first one: the grains did move by more than half the skin).
  EXPECT_EQ(wf.stats().neighbour_rebuilds, steps);
  EXPECT_LT(wr.stats().neighbour_rebuilds, steps / 5);
  EXPECT_GE(wr.stats().neighbour_rebuilds, 3);
  EXPECT_EQ(steps - reused_steps, wr.stats().neighbour_rebuilds);
}

// ENGINE BUG (reported): the neighbour list records the reference positions and the period it
// was built with, but not the alert distance and skin. World::set_settings does not force a
// rebuild either (it does not set topology_changed_). So after set_settings() with a larger
// alert_distance (or a larger neighbour_skin), a list built with the old, smaller margin keeps
// being reused, and pairs within the new alert distance are missed: the contacts then differ
// from those of a fresh rebuild, which breaks the designed property above.
TEST(NeighbourList, LargerAlertDistanceAfterSetSettingsIsHonoured) {
  Settings s;
  World w{s};
  w.add_grain(Vec2(0.0, 5.0), 0.0, 1.0, 1.0);
  w.add_grain(Vec2(1.2, 5.0), 0.0, 1.0, 1.0);  // gap 0.2 > alert + skin = 0.11
  w.step();
  ASSERT_EQ(w.contact_count(), 0u);
  Settings wider = s;
  wider.alert_distance = 0.5;  // the pair is now within alert
  w.set_settings(wider);
  w.step();
  // Reference: the same scene built with the wider alert from the start.
  World ref{wider};
  ref.add_grain(Vec2(0.0, 5.0), 0.0, 1.0, 1.0);
  ref.add_grain(Vec2(1.2, 5.0), 0.0, 1.0, 1.0);
  ref.step();
  ASSERT_EQ(ref.contact_count(), 1u);
  EXPECT_EQ(w.contact_count(), ref.contact_count());
}

}  // namespace
}  // namespace granular
