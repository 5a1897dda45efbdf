// Determinism: a run is a pure function of its scene and settings. Two runs of the same scene
// give bit-identical states, and so does a run whose candidate list is rebuilt at other steps
// (a different neighbour skin): the contacts found, their order and hence the NLGS sweeps do
// not depend on when the list was rebuilt (neighbour_list.hpp).
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "engine/box_scene.hpp"

namespace granular {
namespace {

struct State {
  std::vector<Vec2> position, velocity;
  std::vector<double> angle, angular_velocity;
  std::vector<ContactRecord> contacts;
  long rebuilds = 0;
  long iterations = 0;
};

BoxSceneOptions options() {
  BoxSceneOptions o;
  o.grains = 120;
  o.size_span = 0.5;
  o.lambda_min = 1.0;
  o.lambda_max = 3.0;
  o.aspect = 4.0;
  o.wall_mass_ratio = 0.05;
  o.seed = 11;
  return o;
}

State run(double skin, int steps) {
  Settings s;
  s.time_step = 2e-3;
  s.tolerance = 1.666e-4;
  s.neighbour_skin = skin;
  s.gravity = Vec2(0.0, -1.0);  // grains fall onto each other at once, whatever the layout
  BoxScene scene = build_box_scene(options(), s);
  World& w = scene.world;
  for (int k = 0; k < steps; ++k)
    w.step();
  State st;
  const BodyTable& b = w.bodies();
  st.position = b.position;
  st.velocity = b.velocity;
  st.angle = b.angle;
  st.angular_velocity = b.angular_velocity;
  w.contact_records(st.contacts);
  st.rebuilds = w.stats().neighbour_rebuilds;
  st.iterations = static_cast<long>(w.stats().total_iterations);
  return st;
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

void expect_identical(const State& a, const State& b) {
  // Vec2 is two packed doubles; compare the bytes so that even -0.0 vs 0.0 or NaN count.
  static_assert(sizeof(Vec2) == 2 * sizeof(double));
  EXPECT_TRUE(same_bits(a.position, b.position));
  EXPECT_TRUE(same_bits(a.velocity, b.velocity));
  EXPECT_TRUE(same_bits(a.angle, b.angle));
  EXPECT_TRUE(same_bits(a.angular_velocity, b.angular_velocity));
  EXPECT_EQ(a.iterations, b.iterations);
  ASSERT_EQ(a.contacts.size(), b.contacts.size());
  for (std::size_t k = 0; k < a.contacts.size(); ++k) {
    const ContactRecord &x = a.contacts[k], &y = b.contacts[k];
    EXPECT_EQ(x.a, y.a);
    EXPECT_EQ(x.b, y.b);
    EXPECT_EQ(x.feature, y.feature);
    EXPECT_EQ(std::memcmp(&x.fn, &y.fn, sizeof(double)), 0) << "contact " << k;
    EXPECT_EQ(std::memcmp(&x.ft, &y.ft, sizeof(double)), 0) << "contact " << k;
    EXPECT_EQ(std::memcmp(&x.gap, &y.gap, sizeof(double)), 0) << "contact " << k;
  }
}

constexpr int kSteps = 500;  // grains and wall in contact: dozens of contacts, many sweeps

TEST(Determinism, SameSceneTwiceGivesBitIdenticalStates) {
  const State a = run(0.1, kSteps);
  const State b = run(0.1, kSteps);
  ASSERT_GT(a.contacts.size(), 30u) << "the scene should be in contact by now";
  ASSERT_GT(a.iterations, 10L * kSteps);
  expect_identical(a, b);
}

TEST(Determinism, RebuildingTheCandidateListAtOtherStepsChangesNothing) {
  const State a = run(0.1, kSteps);
  const State b = run(0.35, kSteps);
  // The skins really led to different rebuild schedules.
  ASSERT_NE(a.rebuilds, b.rebuilds);
  expect_identical(a, b);
}

}  // namespace
}  // namespace granular
