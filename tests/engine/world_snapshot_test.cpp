// A world loaded from a snapshot continues bit for bit as the one that was saved.
#include <gtest/gtest.h>

#include <cstring>
#include <sstream>

#include "engine/box_scene.hpp"

namespace granular {
namespace {

bool same_bits(const std::vector<Vec2>& a, const std::vector<Vec2>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(Vec2) * a.size()) == 0;
}

TEST(WorldSnapshot, LoadedWorldContinuesBitForBit) {
  BoxSceneOptions o;
  o.grains = 150;
  o.lambda_max = 4.0;
  o.wall_mass_ratio = 0.05;
  Settings s;
  s.time_step = 2e-3;
  BoxScene scene = build_box_scene(o, s);
  World& w = scene.world;
  for (int k = 0; k < 400; ++k)
    w.step();
  w.set_dof(scene.top, kX, DofMode::Imposed, 0.05);
  w.set_period_rate(-1e-3);  // a changing period is part of the state too
  for (int k = 0; k < 50; ++k)
    w.step();

  std::stringstream snapshot;
  w.save(snapshot);
  World copy = World::load(snapshot);
  EXPECT_EQ(copy.time(), w.time());
  EXPECT_EQ(copy.contact_count(), w.contact_count());
  for (int k = 0; k < 300; ++k) {
    const StepReport a = w.step();
    const StepReport b = copy.step();
    ASSERT_EQ(a.iterations, b.iterations) << "step " << k;
    ASSERT_EQ(a.contacts, b.contacts) << "step " << k;
  }
  EXPECT_TRUE(same_bits(w.bodies().position, copy.bodies().position));
  EXPECT_TRUE(same_bits(w.bodies().velocity, copy.bodies().velocity));
  EXPECT_EQ(std::memcmp(w.bodies().angle.data(), copy.bodies().angle.data(),
                        sizeof(double) * w.bodies().size()),
            0);
  EXPECT_EQ(w.period_length(), copy.period_length());
  EXPECT_GT(w.contact_count(), 50u);  // the grains really are in contact
}

TEST(WorldSnapshot, RefusesWhatIsNotASnapshot) {
  std::stringstream junk("not a snapshot at all");
  EXPECT_THROW(World::load(junk), std::runtime_error);
  World w{Settings{}};
  w.add_grain(Vec2(0.0, 0.0), 0.0, 1.0, 2.0);
  std::stringstream ss;
  w.save(ss);
  const std::string full = ss.str();
  std::stringstream truncated(full.substr(0, full.size() / 2));
  EXPECT_THROW(World::load(truncated), std::runtime_error);
}

}  // namespace
}  // namespace granular
