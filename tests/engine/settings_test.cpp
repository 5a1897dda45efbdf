#include "engine/settings.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/world.hpp"
#include "tests/support/refusal.hpp"

namespace granular {
namespace {
using testing::refusal;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

struct BadSetting {
  std::string field;  // must appear in the message
  std::string value;  // the bad value as printed, must appear in the message
  std::function<void(Settings&)> spoil;
};

TEST(Settings, DefaultsValidate) {
  const Settings s;
  EXPECT_NO_THROW(s.validate());
  EXPECT_GT(s.time_step, 0.0);
  EXPECT_GE(s.theta, 0.5);
  EXPECT_LE(s.theta, 1.0);
  EXPECT_EQ(s.norm, ConvergenceNorm::Quad);
  EXPECT_DOUBLE_EQ(s.friction.get(0, 0), 0.4);
}

TEST(Settings, BoundaryValuesValidate) {
  Settings s;
  s.theta = 0.5;
  EXPECT_NO_THROW(s.validate());
  s.theta = 1.0;
  EXPECT_NO_THROW(s.validate());
  s.relaxation = 2.0;
  s.neighbour_skin = 0.0;
  s.period_length = 0.0;
  s.max_iterations = 1;
  s.check_every = 1;
  EXPECT_NO_THROW(s.validate());
  s.period_length = 12.5;
  s.period_origin = -3.0;
  s.gravity = Vec2(0.0, -9.81);
  EXPECT_NO_THROW(s.validate());
}

TEST(Settings, EachBadValueIsRefusedByName) {
  const std::vector<BadSetting> cases = {
      {"time_step", "0", [](Settings& s) { s.time_step = 0.0; }},
      {"time_step", "-0.001", [](Settings& s) { s.time_step = -1e-3; }},
      {"time_step", "nan", [](Settings& s) { s.time_step = kNan; }},
      {"time_step", "inf", [](Settings& s) { s.time_step = kInf; }},
      {"theta", "0.4", [](Settings& s) { s.theta = 0.4; }},
      {"theta", "1.1", [](Settings& s) { s.theta = 1.1; }},
      {"theta", "nan", [](Settings& s) { s.theta = kNan; }},
      {"tolerance", "0", [](Settings& s) { s.tolerance = 0.0; }},
      {"tolerance", "-1", [](Settings& s) { s.tolerance = -1.0; }},
      {"tolerance", "nan", [](Settings& s) { s.tolerance = kNan; }},
      {"max_iterations", "0", [](Settings& s) { s.max_iterations = 0; }},
      {"max_iterations", "-5", [](Settings& s) { s.max_iterations = -5; }},
      {"check_every", "0", [](Settings& s) { s.check_every = 0; }},
      {"relaxation", "0", [](Settings& s) { s.relaxation = 0.0; }},
      {"relaxation", "2.5", [](Settings& s) { s.relaxation = 2.5; }},
      {"relaxation", "nan", [](Settings& s) { s.relaxation = kNan; }},
      {"alert_distance", "0", [](Settings& s) { s.alert_distance = 0.0; }},
      {"alert_distance", "nan", [](Settings& s) { s.alert_distance = kNan; }},
      {"neighbour_skin", "-0.1", [](Settings& s) { s.neighbour_skin = -0.1; }},
      {"neighbour_skin", "nan", [](Settings& s) { s.neighbour_skin = kNan; }},
      {"gravity.x", "nan", [](Settings& s) { s.gravity = Vec2(kNan, 0.0); }},
      {"gravity.y", "nan", [](Settings& s) { s.gravity = Vec2(0.0, kNan); }},
      {"gravity.y", "inf", [](Settings& s) { s.gravity = Vec2(0.0, kInf); }},
      {"period_length", "-1", [](Settings& s) { s.period_length = -1.0; }},
      {"period_length", "nan", [](Settings& s) { s.period_length = kNan; }},
      {"period_origin", "nan", [](Settings& s) { s.period_origin = kNan; }},
  };
  for (const BadSetting& c : cases) {
    Settings s;
    c.spoil(s);
    const std::string msg = refusal([&] { s.validate(); });
    EXPECT_NE(msg.find(c.field), std::string::npos) << c.field << ": " << msg;
    EXPECT_NE(msg.find("got " + c.value), std::string::npos) << c.field << ": " << msg;
  }
}

TEST(Settings, ConvergenceNormNames) {
  EXPECT_STREQ(to_string(ConvergenceNorm::Quad), "Quad");
  EXPECT_STREQ(to_string(ConvergenceNorm::Maxm), "Maxm");
}

TEST(FrictionTable, SetIsSymmetricAndGrows) {
  FrictionTable t(0.3);
  EXPECT_EQ(t.materials(), 1);
  EXPECT_DOUBLE_EQ(t.get(0, 0), 0.3);
  t.set(0, 1, 0.7);
  EXPECT_EQ(t.materials(), 2);
  EXPECT_DOUBLE_EQ(t.get(0, 1), 0.7);
  EXPECT_DOUBLE_EQ(t.get(1, 0), 0.7);
  EXPECT_DOUBLE_EQ(t.get(1, 1), 0.3);  // new pairs take the value of (0, 0)
  t.set(4, 2, 0.05);
  EXPECT_EQ(t.materials(), 5);
  EXPECT_DOUBLE_EQ(t.get(2, 4), 0.05);
  EXPECT_DOUBLE_EQ(t.get(4, 2), 0.05);
  // Growing keeps every value set before.
  EXPECT_DOUBLE_EQ(t.get(0, 1), 0.7);
  EXPECT_DOUBLE_EQ(t.get(1, 0), 0.7);
  EXPECT_DOUBLE_EQ(t.get(0, 0), 0.3);
  EXPECT_DOUBLE_EQ(t.get(3, 1), 0.3);
  EXPECT_DOUBLE_EQ(t.get(4, 4), 0.3);
  // Overwrite one pair, the others stay.
  t.set(1, 0, 0.0);
  EXPECT_DOUBLE_EQ(t.get(0, 1), 0.0);
  EXPECT_DOUBLE_EQ(t.get(2, 4), 0.05);
  // Every pair is symmetric.
  for (int a = 0; a < t.materials(); ++a)
    for (int b = 0; b < t.materials(); ++b)
      EXPECT_EQ(t.get(a, b), t.get(b, a)) << a << "," << b;
  // Ids beyond the table read as the (0, 0) value.
  EXPECT_DOUBLE_EQ(t.get(9, 2), 0.3);
}

TEST(FrictionTable, DefaultIsPointFour) {
  const FrictionTable t;
  EXPECT_DOUBLE_EQ(t.get(0, 0), 0.4);
  EXPECT_EQ(t.materials(), 1);
}

TEST(FrictionTable, RefusesBadCoefficientsNamingThePair) {
  FrictionTable t(0.5);
  t.set(0, 1, 0.2);
  {
    const std::string msg = refusal([&] { t.set(2, 3, -0.1); });
    EXPECT_NE(msg.find("friction(2,3)"), std::string::npos) << msg;
    EXPECT_NE(msg.find("-0.1"), std::string::npos) << msg;
  }
  {
    const std::string msg = refusal([&] { t.set(1, 4, kNan); });
    EXPECT_NE(msg.find("friction(1,4)"), std::string::npos) << msg;
    EXPECT_NE(msg.find("nan"), std::string::npos) << msg;
  }
  {
    const std::string msg = refusal([&] { t.set(0, 0, kInf); });
    EXPECT_NE(msg.find("friction(0,0)"), std::string::npos) << msg;
  }
  {
    const std::string msg = refusal([&] { t.set(-1, 0, 0.3); });
    EXPECT_NE(msg.find("-1"), std::string::npos) << msg;
  }
  // A refused set changes nothing, not even the size.
  EXPECT_EQ(t.materials(), 2);
  EXPECT_DOUBLE_EQ(t.get(0, 1), 0.2);
  EXPECT_DOUBLE_EQ(t.get(0, 0), 0.5);
}

TEST(Settings, WorldRefusesInvalidSettings) {
  Settings s;
  s.theta = 0.3;
  {
    const std::string msg = refusal([&] { World w(s); });
    EXPECT_NE(msg.find("theta"), std::string::npos) << msg;
  }
  s = Settings{};
  s.time_step = -1.0;
  {
    const std::string msg = refusal([&] { World w(s); });
    EXPECT_NE(msg.find("time_step"), std::string::npos) << msg;
  }
  // set_settings refuses too, and keeps the settings it had.
  World w{Settings{}};
  Settings bad;
  bad.tolerance = 0.0;
  bad.time_step = 5e-3;
  {
    const std::string msg = refusal([&] { w.set_settings(bad); });
    EXPECT_NE(msg.find("tolerance"), std::string::npos) << msg;
  }
  EXPECT_DOUBLE_EQ(w.settings().time_step, Settings{}.time_step);
  EXPECT_DOUBLE_EQ(w.settings().tolerance, Settings{}.tolerance);
}

TEST(Settings, AddGrainRefusesBadSizeByName) {
  World w{Settings{}};
  {
    const std::string msg = refusal([&] { w.add_grain(Vec2(0.0, 1.0), 0.0, 0.0, 1.0); });
    EXPECT_NE(msg.find(" d "), std::string::npos) << msg;
    EXPECT_NE(msg.find("got 0"), std::string::npos) << msg;
  }
  {
    const std::string msg = refusal([&] { w.add_grain(Vec2(0.0, 1.0), 0.0, 1.0, 0.9); });
    EXPECT_NE(msg.find("lambda"), std::string::npos) << msg;
  }
  {
    const std::string msg = refusal([&] { w.add_grain(Vec2(0.0, 1.0), 0.0, 1.0, 2.0, 0, 0.0); });
    EXPECT_NE(msg.find("density"), std::string::npos) << msg;
  }
  {
    const std::string msg = refusal([&] { w.add_grain(Vec2(kNan, 1.0), 0.0, 1.0, 1.0); });
    EXPECT_NE(msg.find("position x"), std::string::npos) << msg;
  }
  // Nothing was added by the refused calls.
  EXPECT_EQ(w.bodies().size(), 0u);
  EXPECT_EQ(w.contactors().size(), 0u);
  const BodyId b = w.add_grain(Vec2(0.0, 1.0), 0.0, 1.0, 1.0);
  EXPECT_EQ(b, 0u);
  EXPECT_EQ(w.bodies().size(), 1u);
}

}  // namespace
}  // namespace granular
