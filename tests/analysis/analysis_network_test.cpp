// Active contacts, floating grains and coordination on hand-built frames
// (analysis/contact_network.hpp): 0, 1 and 2 contacts, contacts without force, a two-point pair,
// wall contacts, glue bonds, the threshold, and Z per shape class.
#include <gtest/gtest.h>

#include <vector>

#include "analysis/contact_network.hpp"
#include "analysis/frame_analysis.hpp"
#include "tests/support/refusal.hpp"

namespace granular {
namespace {

// Grains on a line at x = 0, 1, 2, ... (y = 1), period 100, walls at y = 0 and y = 10.
Frame line_of_grains(int n, double lambda = 1.0) {
  Frame f;
  f.period_length = 100.0;
  f.bottom_level = 0.0;
  f.top_level = 10.0;
  for (int i = 0; i < n; ++i) {
    f.position.emplace_back(double(i), 1.0);
    f.angle.push_back(0.0);
    f.diameter.push_back(1.0);
    f.lambda.push_back(lambda);
    f.velocity.emplace_back(0.0, 0.0);
    f.angular_velocity.push_back(0.0);
    f.glued.push_back(0);
  }
  return f;
}

// A contact point between grains a and b (or a and a wall code) with normal force fn.
void touch(Frame& f, int a, int b, double fn, std::uint8_t feature = 0) {
  FrameContact c;
  c.a = a;
  c.b = b;
  c.feature = feature;
  if (b >= 0) {
    c.branch = f.position[b] - f.position[a];
    c.normal = c.branch.normalized();
    c.point = f.position[a] + 0.5 * c.branch;
  } else {
    const double level = b == kBottomWall ? f.bottom_level : f.top_level;
    c.point = Vec2(f.position[a].x(), level);
    c.branch = c.point - f.position[a];
    c.normal = c.branch.normalized();
  }
  c.fn = fn;
  f.contacts.push_back(c);
}

ContactNetwork network_of(const Frame& f, double threshold = 0.0) {
  f.validate();
  ContactNetwork n;
  NetworkOptions o;
  o.force_threshold = threshold;
  build_contact_network(f, o, n);
  return n;
}

TEST(AnalysisNetwork, FloatingGrainsHaveFewerThanTwoActiveContacts) {
  // 0 alone; 1 - 2 - 3 a chain (1 and 3 have one contact each); 4 touches 3 without force.
  Frame f = line_of_grains(5);
  touch(f, 1, 2, 1.0);
  touch(f, 2, 3, 1.0);
  touch(f, 3, 4, 0.0);
  const ContactNetwork n = network_of(f);
  EXPECT_EQ(n.active, (std::vector<std::int32_t>{0, 1, 2, 1, 0}));
  EXPECT_EQ(n.floating, (std::vector<std::uint8_t>{1, 1, 0, 1, 1}));
  EXPECT_EQ(n.floating_grains, 4);
  EXPECT_DOUBLE_EQ(n.floating_fraction(), 0.8);
  EXPECT_EQ(n.active_branches, 2);
  // Grain 2 carries, but its partners float: no contact between two carrying grains.
  EXPECT_EQ(n.carrying_pairs, 0);
  EXPECT_EQ(n.coordination, 0.0);
}

TEST(AnalysisNetwork, CoordinationCountsContactsBetweenCarryingGrains) {
  // A ring 0-1-2-3-0 (every grain has two contacts) and a rattler 4 hanging on 0.
  Frame f = line_of_grains(5);
  touch(f, 0, 1, 1.0);
  touch(f, 1, 2, 2.0);
  touch(f, 2, 3, 1.0);
  touch(f, 0, 3, 0.5);
  touch(f, 0, 4, 0.1);
  const ContactNetwork n = network_of(f);
  EXPECT_EQ(n.floating, (std::vector<std::uint8_t>{0, 0, 0, 0, 1}));
  EXPECT_EQ(n.carrying_pairs, 4);  // the contact with the rattler does not count
  EXPECT_DOUBLE_EQ(n.coordination, 2.0 * 4 / 4);
  EXPECT_EQ(n.z, (std::vector<std::int32_t>{2, 2, 2, 2, 0}));
  // A threshold of 0.5 makes 0-3 (0.5, not above) and 0-4 inactive: 0, 3 and 4 then float.
  const ContactNetwork t = network_of(f, 0.5);
  EXPECT_EQ(t.floating, (std::vector<std::uint8_t>{1, 0, 0, 1, 1}));
  EXPECT_EQ(t.carrying_pairs, 1);  // 1-2
  EXPECT_DOUBLE_EQ(t.coordination, 1.0);
}

TEST(AnalysisNetwork, ATwoPointContactCountsOnce) {
  // Two parallel RCRs touching along their flat sides: two points of one pair, adjacent.
  Frame f = line_of_grains(3, 3.0);
  touch(f, 0, 1, 0.7, 0);
  touch(f, 0, 1, 0.3, 1);
  const ContactNetwork n = network_of(f);
  ASSERT_EQ(n.pairs.size(), 1u);
  EXPECT_EQ(n.pairs[0].points, 2);
  EXPECT_DOUBLE_EQ(n.pairs[0].fn, 1.0);
  EXPECT_EQ(n.active[0], 1);
  EXPECT_EQ(n.active[1], 1);
  EXPECT_EQ(n.floating_grains, 3);  // one contact each, however many points
  EXPECT_EQ(n.active_points, 2);
  EXPECT_EQ(n.active_branches, 1);
  // One point without force: the pair still carries, and still counts once.
  Frame g = line_of_grains(3, 3.0);
  touch(g, 0, 1, 0.0, 0);
  touch(g, 0, 1, 0.4, 1);
  touch(g, 1, 2, 0.4, 0);
  const ContactNetwork m = network_of(g);
  EXPECT_EQ(m.active, (std::vector<std::int32_t>{1, 2, 1}));
  EXPECT_EQ(m.active_points, 2);
  // With a threshold, the pair's summed normal force decides, not each point's.
  Frame h = line_of_grains(2, 3.0);
  touch(h, 0, 1, 0.3, 0);
  touch(h, 0, 1, 0.3, 1);
  EXPECT_EQ(network_of(h, 0.5).active_branches, 1);
  EXPECT_EQ(network_of(h, 0.5).active_points, 0);
}

TEST(AnalysisNetwork, WallContactsAndGlueBondsCountForFloatingButNotForZ) {
  // A column: 0 on the bottom wall and touching 1; 1 touching 0 and 2; 2 touching 1 and the
  // top wall.
  Frame f = line_of_grains(3);
  f.top_level = 3.0;
  for (int i = 0; i < 3; ++i)
    f.position[i] = Vec2(0.0, 0.5 + i);
  touch(f, 0, kBottomWall, 1.0);
  touch(f, 0, 1, 1.0);
  touch(f, 1, 2, 1.0);
  touch(f, 2, kTopWall, 1.0);
  const ContactNetwork n = network_of(f);
  EXPECT_EQ(n.floating_grains, 0);
  EXPECT_EQ(n.active_wall_contacts, 2);
  EXPECT_EQ(n.carrying_pairs, 2);
  EXPECT_DOUBLE_EQ(n.coordination, 2.0 * 2 / 3);
  // Glue 0 to the bottom wall: its wall contact is gone (it is part of the wall's body), and
  // the load it passes to the wall is its contact with it.
  Frame g = f;
  g.contacts.erase(g.contacts.begin());
  g.glued[0] = -1;
  const ContactNetwork m = network_of(g);
  ASSERT_EQ(m.virtuals.size(), 1u);
  EXPECT_NEAR(m.virtuals[0].fn(), 1.0, 1e-15);  // pressed onto the wall by grain 1
  EXPECT_EQ(m.floating_grains, 0);
  EXPECT_EQ(m.active_wall_contacts, 2);
  // A glued grain pulled away from its wall (no compression through it) has no active bond.
  Frame h = g;
  h.contacts[0].fn = 0.0;  // 0 - 1 without force
  const ContactNetwork k = network_of(h);
  EXPECT_EQ(k.active[0], 0);
  EXPECT_EQ(k.floating[0], 1);
}

TEST(AnalysisNetwork, CoordinationPerShapeClass) {
  // Disks 0..3 and RCRs 4..5 (lambda 2.5): a ring 0-1-2-3, and 4, 5 each on 0 and 1; and a
  // floating disk 6 and a floating RCR 7.
  Frame f = line_of_grains(8);
  f.lambda[4] = f.lambda[5] = f.lambda[7] = 2.5;
  touch(f, 0, 1, 1.0);
  touch(f, 1, 2, 1.0);
  touch(f, 2, 3, 1.0);
  touch(f, 0, 3, 1.0);
  touch(f, 0, 4, 1.0);
  touch(f, 1, 4, 1.0);
  touch(f, 0, 5, 1.0);
  touch(f, 1, 5, 1.0);
  touch(f, 6, 2, 1.0);
  const ContactNetwork n = network_of(f);
  const ShapeClassBins bins = shape_class_bins(1.0, 0.0, 2.5);
  ASSERT_EQ(bins.count, 2);
  std::vector<ClassConnectivity> c;
  class_connectivity(f, n, bins, c);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0].grains, 5);
  EXPECT_EQ(c[0].floating, 1);
  EXPECT_EQ(c[1].grains, 3);
  EXPECT_EQ(c[1].floating, 1);
  // z: 0 -> 1, 3, 4, 5 (4); 1 -> 0, 2, 4, 5 (4); 2 -> 1, 3 (2; 6 floats); 3 -> 2, 0 (2).
  EXPECT_DOUBLE_EQ(c[0].coordination, (4 + 4 + 2 + 2) / 4.0);
  EXPECT_DOUBLE_EQ(c[1].coordination, 2.0);
  EXPECT_DOUBLE_EQ(c[0].floating_fraction, 0.2);
  EXPECT_DOUBLE_EQ(c[1].floating_fraction, 1.0 / 3.0);
  // The classes' Z weighted by their carrying grains is Z.
  EXPECT_DOUBLE_EQ((4 * c[0].coordination + 2 * c[1].coordination) / 6.0, n.coordination);
}

TEST(AnalysisNetwork, RefusesANegativeThreshold) {
  const Frame f = line_of_grains(1);
  ContactNetwork n;
  NetworkOptions o;
  o.force_threshold = -1.0;
  EXPECT_NE(testing::refusal([&] { build_contact_network(f, o, n); }).find("-1"),
            std::string::npos);
}

}  // namespace
}  // namespace granular
