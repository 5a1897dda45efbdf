// Run health (protocol/run_health.hpp): each check trips on a row that departs from the dense
// flow under P in its way, and only on it; a warning counts its rows, a failure ends the checks.
#include "protocol/run_health.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <utility>

#include <limits>
#include <string>

namespace granular {
namespace {

std::string format_signed(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%+.4f", v);
  return buf;
}

constexpr double kP = 2.0;
constexpr double kNuC = 0.80;
constexpr double kFlowEnergy = 0.5;

SeriesRow sound(double strain) {
  SeriesRow r;
  r.strain = strain;
  r.solid_fraction = 0.79;
  r.sxx = 1.9;
  r.syy = 2.1;
  r.sxy = 0.6;
  r.wall_normal = 2.05;
  r.kinetic_energy = 0.4;
  return r;
}

RunHealth health() {
  return RunHealth(kP, kNuC, kFlowEnergy);
}

TEST(RunHealth, SoundRowsRaiseNothing) {
  RunHealth h = health();
  for (int i = 0; i <= 100; ++i)
    EXPECT_EQ(h.check_row(sound(0.01 * i)), nullptr);
  CompressionReport c;
  c.reached = true;
  c.solid_fraction = 0.81;
  c.sxx_over_syy = 1.05;
  h.check_compression(c);
  h.check_convergence(5, 1000);
  h.note_unglued(0, 10.0);
  EXPECT_STREQ(h.status(), "ok");
  EXPECT_TRUE(h.issues().empty());
}

struct Trip {
  const char* check;
  bool fatal;
  void (*spoil)(SeriesRow&);
};

TEST(RunHealth, EachRowCheckTripsOnItsDeparture) {
  const Trip trips[] = {
      {"stress", true, [](SeriesRow& r) { r.sxx = 1001.0 * kP; }},
      {"stress", false, [](SeriesRow& r) { r.syy = -11.0 * kP; }},
      {"stress", true, [](SeriesRow& r) { r.sxy = std::numeric_limits<double>::quiet_NaN(); }},
      {"solid_fraction", true, [](SeriesRow& r) { r.solid_fraction = kNuC - 0.16; }},
      {"solid_fraction", false, [](SeriesRow& r) { r.solid_fraction = kNuC - 0.08; }},
      {"wall_load", false, [](SeriesRow& r) { r.wall_normal = 0.5 * kP; }},
      {"wall_load", false, [](SeriesRow& r) { r.wall_normal = 1.8 * kP; }},
      {"wall_load", false, [](SeriesRow& r) { r.wall_normal = 0.1 * kP; }},  // one row only
      {"kinetic_energy", false, [](SeriesRow& r) { r.kinetic_energy = 5.1 * kFlowEnergy; }},
  };
  for (const Trip& t : trips) {
    RunHealth h = health();
    EXPECT_EQ(h.check_row(sound(0.0)), nullptr);
    SeriesRow bad = sound(0.25);
    t.spoil(bad);
    const HealthIssue* f = h.check_row(bad);
    EXPECT_EQ(f != nullptr, t.fatal) << t.check;
    ASSERT_EQ(h.issues().size(), 1u) << t.check;
    const HealthIssue& i = h.issues()[0];
    EXPECT_EQ(i.check, t.check);
    EXPECT_EQ(i.fatal, t.fatal);
    EXPECT_DOUBLE_EQ(i.strain, 0.25);
    EXPECT_NE(i.message.find("0.25"), std::string::npos) << i.message;
    EXPECT_STREQ(h.status(), t.fatal ? "failed" : "warning");
    EXPECT_EQ(h.failed(), t.fatal);
  }
}

TEST(RunHealth, WallUnloadedForFiveRowsOverAFewPercentStrainFailsTheRun) {
  RunHealth h = health();
  h.check_row(sound(0.0));
  auto unloaded = [](double strain) {
    SeriesRow r = sound(strain);
    r.wall_normal = 0.0;
    return r;
  };
  // Rows every 0.05 of strain: four unloaded rows, a loaded one (the count starts again), then
  // five unloaded rows (0.25 of strain) end the run.
  for (int i = 1; i <= 4; ++i)
    EXPECT_EQ(h.check_row(unloaded(0.05 * i)), nullptr) << i;
  EXPECT_EQ(h.check_row(sound(0.25)), nullptr);
  for (int i = 6; i <= 10; ++i)
    EXPECT_EQ(h.check_row(unloaded(0.05 * i)) != nullptr, i == 10) << i;
  ASSERT_TRUE(h.failed());
  EXPECT_EQ(h.failure()->check, "wall_load");
  EXPECT_NE(h.failure()->message.find("lost the sample"), std::string::npos);
  EXPECT_NE(h.failure()->message.find("from strain 0.3000"), std::string::npos)
      << h.failure()->message;

  // Rows every 0.01: a light wall bouncing off a fast shear for five rows (0.05 of strain)
  // only warns; the run fails once the wall has been away for 0.2 of strain (twenty rows).
  RunHealth bouncing = health();
  bouncing.check_row(sound(0.0));
  for (int i = 1; i <= 22; ++i)
    EXPECT_EQ(bouncing.check_row(unloaded(0.01 * i)) != nullptr, i >= 20) << i;
}

TEST(RunHealth, FirstRowWallIsNotJudged) {
  // The row at strain 0 is the state at the start of the shear, not a mean over steps.
  RunHealth h = health();
  SeriesRow r = sound(0.0);
  r.wall_normal = 0.0;
  EXPECT_EQ(h.check_row(r), nullptr);
  EXPECT_TRUE(h.issues().empty());
}

TEST(RunHealth, WarningsCountTheirRowsAndKeepTheFirst) {
  RunHealth h = health();
  for (int i = 1; i <= 3; ++i) {
    SeriesRow r = sound(0.1 * i);
    r.kinetic_energy = 10.0 * kFlowEnergy;
    h.check_row(r);
  }
  ASSERT_EQ(h.issues().size(), 1u);
  EXPECT_EQ(h.issues()[0].rows, 3);
  EXPECT_DOUBLE_EQ(h.issues()[0].strain, 0.1);
  EXPECT_NE(describe(h.issues()[0]).find("kinetic_energy: "), std::string::npos);
  EXPECT_NE(describe(h.issues()[0]).find("(3 rows)"), std::string::npos);
}

TEST(RunHealth, AfterAFailureNothingMoreIsChecked) {
  RunHealth h = health();
  SeriesRow r = sound(0.1);
  r.solid_fraction = 0.2;
  const HealthIssue* f = h.check_row(r);
  ASSERT_NE(f, nullptr);
  SeriesRow later = sound(0.2);
  later.kinetic_energy = 100.0;
  EXPECT_EQ(h.check_row(later), f);
  EXPECT_EQ(h.issues().size(), 1u);
}

TEST(RunHealth, CompressionConvergenceAndGluedLayers) {
  RunHealth h = health();
  CompressionReport c;
  c.reached = false;
  c.steps = 20000;
  c.solid_fraction = 0.78;
  h.check_compression(c);
  CompressionReport skewed;
  skewed.reached = true;
  skewed.solid_fraction = 0.8;
  skewed.sxx_over_syy = 0.83;
  h.check_compression(skewed);
  h.check_convergence(11, 1000);
  h.note_unglued(2, 7.8);
  h.note_cell(120, 17.5, 3.0, 18.0, 8.2);  // held at the floor; 0.37 longest grains high
  h.note_cell(0, 17.5, 20.0, 20.0, 8.2);   // 2.4 longest grains each way: nothing
  ASSERT_EQ(h.issues().size(), 6u);
  EXPECT_EQ(h.issues()[0].check, "compression");
  EXPECT_NE(h.issues()[0].message.find("did not meet its criteria"), std::string::npos);
  EXPECT_EQ(h.issues()[1].check, "isotropy");
  EXPECT_NE(h.issues()[1].message.find("0.830"), std::string::npos) << h.issues()[1].message;
  EXPECT_EQ(h.issues()[2].check, "convergence");
  EXPECT_NE(h.issues()[2].message.find("11 of 1000"), std::string::npos);
  EXPECT_EQ(h.issues()[3].check, "glued_layers");
  EXPECT_EQ(h.issues()[4].check, "period_floor");
  EXPECT_NE(h.issues()[4].message.find("120 steps"), std::string::npos) << h.issues()[4].message;
  EXPECT_EQ(h.issues()[5].check, "thin_sample");
  EXPECT_NE(h.issues()[5].message.find("0.37 longest grains high"), std::string::npos)
      << h.issues()[5].message;
  for (const HealthIssue& i : h.issues())
    EXPECT_EQ(describe(i).find("rows)"), std::string::npos) << describe(i);
  EXPECT_FALSE(h.failed());
  EXPECT_STREQ(h.status(), "warning");
  // 1 % exactly is not a warning.
  RunHealth edge = health();
  edge.check_convergence(10, 1000);
  EXPECT_TRUE(edge.issues().empty());
}

// The contact stress against the wall loads over the steady window: within 0.1 P no warning;
// beyond, in either component and either sign, one that names both values.
TEST(RunHealth, SteadyStressOffTheWallLoadsIsWarned) {
  SteadyState s;
  s.rows = 10;
  s.from_strain = 0.8;
  s.balance_yy.mean = 0.049;  // the largest of four 150-grain runs at I = 1e-2
  s.balance_xy.mean = -0.028;
  RunHealth sound = health();
  sound.check_balance(s);
  EXPECT_TRUE(sound.issues().empty());
  for (const auto& [yy, xy] : {std::pair{0.28, 0.05}, std::pair{-0.02, -0.74}}) {
    s.balance_yy.mean = yy;
    s.balance_xy.mean = xy;
    RunHealth h = health();
    h.check_balance(s);
    ASSERT_EQ(h.issues().size(), 1u);
    EXPECT_EQ(h.issues()[0].check, "balance");
    EXPECT_FALSE(h.issues()[0].fatal);
    EXPECT_DOUBLE_EQ(h.issues()[0].strain, 0.8);
    const std::string& m = h.issues()[0].message;
    EXPECT_NE(m.find(format_signed(yy)), std::string::npos) << m;
    EXPECT_NE(m.find(format_signed(xy)), std::string::npos) << m;
  }
  // A window without rows says nothing.
  SteadyState empty;
  empty.balance_yy.mean = 1.0;
  RunHealth none = health();
  none.check_balance(empty);
  EXPECT_TRUE(none.issues().empty());
}

}  // namespace
}  // namespace granular

namespace granular {
namespace {

// A barostat that ran away (150 runs of 50 equal disks at I = 0.02 ended 56 compressions at
// solid fractions of 1e-5 to 0.21, one layer high) gave results that looked like any other
// with two warnings; such a run now fails at the start of its shear.
TEST(RunHealth, ACompressionThatDivergedFailsTheRun) {
  for (double nu : {0.0, 1.2e-5, 0.187, 0.2999}) {
    SCOPED_TRACE(nu);
    RunHealth h(1.0, nu, 1.0);
    CompressionReport c;
    c.reached = false;
    c.steps = 100000;
    c.solid_fraction = nu;
    c.p = 0.63;
    h.check_compression(c);
    ASSERT_TRUE(h.failed());
    EXPECT_EQ(h.failure()->check, "compression");
    EXPECT_NE(h.failure()->message.find("diverged instead of densifying"), std::string::npos)
        << h.failure()->message;
  }
  RunHealth loose(1.0, 0.55, 1.0);
  CompressionReport c;
  c.reached = true;
  c.solid_fraction = 0.55;  // loose, but a packing: elongated grains can be
  loose.check_compression(c);
  EXPECT_FALSE(loose.failed());
}

}  // namespace
}  // namespace granular
