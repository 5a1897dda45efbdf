// The study protocol on a small sample: compression to the pressure, shear at the inertial
// number, momentum balance of the stress, checkpoint and restart, and a disks-only steady state
// against published values.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <sstream>

#include "protocol/sample.hpp"
#include "protocol/simple_shear.hpp"

namespace granular {
namespace {

RunParams disks_params() {
  RunParams p;
  p.shape_case = ShapeCase::A;
  p.particles = 150;
  p.size_span = 0.5;
  p.lambda_min = p.lambda_max = 1.0;  // disks
  p.inertial_number = 1e-2;           // ten times the study's, to keep the test short
  p.target_strain = 0.6;
  p.output_every_strain = 0.02;
  p.seed = 3;
  return p;
}

// One compressed and sheared sample (about half a minute), checked by the test below. ctest runs
// every test in a process of its own, so the checks on it are one test rather than several
// that would each prepare it again.
const SimpleShear& sheared_disks() {
  static SimpleShear* run = [] {
    auto* r = new SimpleShear(disks_params());
    r->compress(40000);
    r->shear({});
    return r;
  }();
  return *run;
}

void compression_reaches_the_pressure() {
  const CompressionReport& c = sheared_disks().compression();
  EXPECT_TRUE(c.reached);
  EXPECT_NEAR(c.p, 1.0, 0.01);  // p = P within 1 % (window mean)
  // The barostat on the period brings sigma_xx to P as well: close to isotropic.
  EXPECT_NEAR(c.sxx_over_syy, 1.0, 0.1);
  EXPECT_GT(c.solid_fraction, 0.75);
  EXPECT_LT(c.solid_fraction, 0.87);
}

void wall_velocity_follows_the_inertial_number() {
  const SimpleShear& run = sheared_disks();
  const RunParams p = disks_params();
  const double mean_d = number_mean_size(draw_grains(p));
  const double gamma_dot = p.inertial_number * std::sqrt(p.pressure / 1.0) / mean_d;
  EXPECT_DOUBLE_EQ(run.shear_rate(), gamma_dot);
  EXPECT_DOUBLE_EQ(run.wall_velocity(), gamma_dot * run.initial_height());
  // The top wall body really moves at it, and the strain reached is the target.
  const BodyTable& b = run.world().bodies();
  const BodyId top = static_cast<BodyId>(b.size() - 1);
  EXPECT_DOUBLE_EQ(b.velocity[top].x(), run.wall_velocity());
  // The run takes a whole number of steps: the strain is the target to within one step.
  EXPECT_NEAR(run.strain(), p.target_strain, gamma_dot * p.time_step);
}

void steady_stress_balances_the_wall_forces() {
  const SimpleShear& run = sheared_disks();
  double syy = 0.0, sxy = 0.0, wall_n = 0.0, wall_s = 0.0;
  int n = 0;
  for (const SeriesRow& r : run.series()) {
    if (r.strain < 0.3) continue;  // past the peak
    syy += r.syy;
    sxy += r.sxy;
    wall_n += r.wall_normal;
    wall_s += r.wall_shear;
    ++n;
  }
  ASSERT_GT(n, 10);
  syy /= n, sxy /= n, wall_n /= n, wall_s /= n;
  std::printf("sigma_yy %.4f  wall normal %.4f  sigma_xy %.4f  wall shear %.4f\n", syy, wall_n, sxy,
              wall_s);
  EXPECT_NEAR(wall_n, 1.0, 0.03);  // the top wall is held by P
  // Momentum balance: the stress from the contacts equals the load on the top wall, normal
  // and shear (the wall resists the shear: both negative).
  EXPECT_NEAR(syy / wall_n, 1.0, 0.03);
  EXPECT_LT(sxy, 0.0);
  EXPECT_NEAR(sxy / wall_s, 1.0, 0.08);
}

// Frictional disks (mu = 0.4) in quasi-static simple shear: q/p about 0.26-0.30 and solid
// fraction about 0.80-0.82 (da Cruz et al., Phys. Rev. E 72, 021309 (2005); Azema & Radjai,
// Phys. Rev. E 81, 051304 (2010), lambda = 1).
//
// This sample is small (150 grains), short (60 % strain) and sheared at I = 1e-2, so the bands
// are wide. It passes thanks to the protocol's 90 % warm start: with the full warm start, a
// grain locked in a pocket of a glued layer ratchets its forces up and q/p reaches 0.55
// (simple_shear.cpp, settings_for).
void disks_reach_published_steady_values() {
  const SteadyState s = sheared_disks().steady_state();
  std::printf("steady q/p %.4f +- %.4f, nu %.4f +- %.4f, Z %.3f, c0 %.3f (%d rows)\n",
              s.q_over_p.mean, s.q_over_p.std, s.solid_fraction.mean, s.solid_fraction.std,
              s.coordination.mean, s.floating_fraction.mean, s.rows);
  EXPECT_GE(s.rows, 5);
  EXPECT_GT(s.q_over_p.mean, 0.2);
  EXPECT_LT(s.q_over_p.mean, 0.42);
  EXPECT_GT(s.solid_fraction.mean, 0.77);
  EXPECT_LT(s.solid_fraction.mean, 0.85);
}

TEST(SimpleShear, SmallDiskSampleCompressesShearsAndBalances) {
  {
    SCOPED_TRACE("compression reaches the pressure with a steady solid fraction");
    compression_reaches_the_pressure();
  }
  {
    SCOPED_TRACE("the wall velocity follows the inertial number");
    wall_velocity_follows_the_inertial_number();
  }
  {
    SCOPED_TRACE("the steady stress balances the wall forces");
    steady_stress_balances_the_wall_forces();
  }
  {
    SCOPED_TRACE("disks reach published steady values");
    disks_reach_published_steady_values();
  }
}

TEST(SimpleShear, RestartFromACheckpointIsBitIdentical) {
  RunParams p;
  p.shape_case = ShapeCase::B;
  p.particles = 80;
  p.size_span = 0.5;
  p.lambda_max = 3.0;
  p.inertial_number = 2e-2;
  p.target_strain = 0.06;
  p.output_every_strain = 0.01;
  p.checkpoint_every_strain = 0.02;
  SimpleShear a(p);
  a.compress(4000);
  std::string second_checkpoint;
  int checkpoints = 0;
  ShearObserver obs;
  obs.on_checkpoint = [&] {
    if (++checkpoints == 2) {
      std::ostringstream out;
      a.save_checkpoint(out);
      second_checkpoint = out.str();
    }
  };
  ASSERT_TRUE(a.shear(obs));
  ASSERT_GE(checkpoints, 2);  // every 0.02 of strain, none at the very end

  std::istringstream in(second_checkpoint);
  SimpleShear b = SimpleShear::load_checkpoint(in, p);
  EXPECT_NEAR(b.strain(), 0.04, 1e-3);  // the second checkpoint, to within a step
  ASSERT_TRUE(b.shear({}));
  const BodyTable& ba = a.world().bodies();
  const BodyTable& bb = b.world().bodies();
  ASSERT_EQ(ba.size(), bb.size());
  EXPECT_EQ(std::memcmp(ba.position.data(), bb.position.data(), sizeof(Vec2) * ba.size()), 0);
  EXPECT_EQ(std::memcmp(ba.velocity.data(), bb.velocity.data(), sizeof(Vec2) * ba.size()), 0);
  ASSERT_EQ(a.series().size(), b.series().size());
  EXPECT_EQ(std::memcmp(&a.series().back(), &b.series().back(), sizeof(SeriesRow)), 0);

  // A checkpoint made for other parameters is refused.
  RunParams other = p;
  other.seed = 99;
  std::istringstream again(second_checkpoint);
  EXPECT_THROW(SimpleShear::load_checkpoint(again, other), std::runtime_error);
}

}  // namespace
}  // namespace granular
