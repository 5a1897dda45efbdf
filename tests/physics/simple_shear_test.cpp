// The study protocol on a small sample: compression to the pressure, shear at the inertial
// number, momentum balance of the stress, checkpoint and restart, and a disks-only steady state
// against published values.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <sstream>

#include <deque>
#include <memory>
#include <vector>

#include "analysis/frame_stress.hpp"
#include "protocol/capture_frame.hpp"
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

// The top wall's x, unwrapped, with the time and the reported strain of a series row.
struct WallSample {
  double time = 0.0, x = 0.0, strain = 0.0;
};

// One compressed and sheared sample (about half a minute), checked by the test below, with what
// the checks measure on their own: the frame at the end of the compression (contact forces,
// walls, grains), and the top wall's position at every row and at the end of the shear. ctest
// runs every test in a process of its own, so the checks on it are one test rather than several
// that would each prepare it again.
// Every step of the compression: the walls' loads over the step, the contact stress of the
// step's frame (analysis library) and the free grains' momentum at its end.
struct CompressionStep {
  double time = 0.0, period = 0.0;
  double top_load = 0.0, bottom_load = 0.0;  // the grains' force on each wall, per length
  double sxx = 0.0, syy = 0.0;
  double momentum_y = 0.0;
};

struct ShearedDisks {
  std::unique_ptr<SimpleShear> run;
  std::deque<CompressionStep> steps;  // the last 2 time units, every step (and one before)
  Frame compressed;
  std::vector<WallSample> wall;  // wall[0]: the end of the compression
};

const ShearedDisks& sheared_disks() {
  static const ShearedDisks* disks = [] {
    auto* d = new ShearedDisks;
    d->run = std::make_unique<SimpleShear>(disks_params());
    SimpleShear& r = *d->run;
    std::vector<ContactRecord> records;
    CompressionObserver watch;
    watch.on_step = [d, &r](std::int64_t, const std::vector<ContactRecord>& step_records) {
      const BodyTable& b = r.world().bodies();
      const BodyId top = static_cast<BodyId>(b.size() - 1);
      CompressionStep st;
      st.time = r.world().time();
      st.period = r.world().period_length();
      for (const ContactRecord& k : step_records) {
        // The force acts on body_b, its opposite on body_a; a wall may be either.
        const double fy = (k.fn * k.normal + k.ft * perp(k.normal)).y() / st.period;
        const bool a_wall = b.has_wall[k.body_a] != 0, b_wall = b.has_wall[k.body_b] != 0;
        if (b_wall) (k.body_b == top ? st.top_load : st.bottom_load) += k.body_b == top ? fy : -fy;
        if (a_wall) (k.body_a == top ? st.top_load : st.bottom_load) += k.body_a == top ? -fy : fy;
      }
      for (BodyId i = 0; i < static_cast<BodyId>(b.size()); ++i)
        if (!b.has_wall[i] && !b.absorbed[i]) st.momentum_y += b.mass[i] * b.velocity[i].y();
      const StressState stress = frame_stress(capture_frame(r.world(), step_records));
      st.sxx = stress.xx;
      st.syy = stress.yy;
      d->steps.push_back(st);
      if (d->steps.size() > 1001) d->steps.pop_front();
    };
    r.compress(40000, watch);
    r.world().contact_records(records);
    d->compressed = capture_frame(r.world(), records);
    const auto top_x = [&r] {
      const BodyTable& b = r.world().bodies();
      return b.position[static_cast<BodyId>(b.size() - 1)].x();
    };
    d->wall.push_back({r.world().time(), top_x(), 0.0});
    // The wall's x is wrapped into the period; it moves far less than half a period per row.
    const auto sample = [d, &r, top_x](double strain) {
      const double L = r.world().period_length();
      double x = top_x();
      x += L * std::nearbyint((d->wall.back().x - x) / L);
      d->wall.push_back({r.world().time(), x, strain});
    };
    ShearObserver obs;
    obs.on_row = [sample](const SeriesRow& row) { sample(row.strain); };
    r.shear(obs);
    sample(r.strain());
    return d;
  }();
  return *disks;
}

// The compression's own criteria (window mean of the protocol's p within 1 % of P, steady solid
// fraction) are what `reached` reports. These checks measure the last 2 time units without
// them: the forces the grains put on each wall (the top one is held by P per length; the bottom
// one, fixed, takes what the sample transmits: there is no gravity) and the contact stress the
// analysis library computes from frames. All are time means over every step, because the
// contact forces are spiky: with the solve rounded as before the 128-byte solver rows, the means
// of 50 samples (every 20 steps, when the protocol samples its criteria) were 0.96 to 1.11 P at
// the bottom over seeds 1 to 8 where the time means were 0.99 to 1.02, and the sampled frames'
// sigma_yy was 0.95 to 1.15 of the sampled bottom load over seeds 1 to 6. Between the two
// walls, the momentum theorem holds exactly: the walls' impulse on the free grains over the
// window is the change of their momentum (no other force acts on them).
void compression_reaches_the_pressure() {
  const ShearedDisks& d = sheared_disks();
  const CompressionReport& c = d.run->compression();
  EXPECT_TRUE(c.reached);
  ASSERT_EQ(d.steps.size(), 1001u);  // 2 time units of steps, and the state before them
  CompressionStep mean;
  double top = 0.0, bottom = 0.0, impulse = 0.0, scale = 0.0;
  const double dt = d.run->params().time_step;
  for (std::size_t k = 1; k < d.steps.size(); ++k) {
    const CompressionStep& s = d.steps[k];
    top += s.top_load / 1000.0;
    bottom += s.bottom_load / 1000.0;
    mean.sxx += s.sxx / 1000.0;
    mean.syy += s.syy / 1000.0;
    impulse += dt * (s.bottom_load - s.top_load) * s.period;
    scale += dt * (s.bottom_load + s.top_load) * s.period;
  }
  const double change = d.steps.back().momentum_y - d.steps.front().momentum_y;
  std::printf(
      "compressed (time means of the last 2 time units): wall loads top %.4f bottom %.4f, "
      "frame sxx %.4f syy %.4f; the walls' impulse on the grains %.9f, their momentum change "
      "%.9f\n",
      top, bottom, mean.sxx, mean.syy, impulse, change);
  EXPECT_NEAR(impulse, change, 1e-12 * scale);
  // The top wall, free in y with a mass, may still be settling: its mean load is P minus its
  // mass times its mean acceleration.
  EXPECT_NEAR(top, 1.0, 0.03);
  // The bottom wall takes the top's load less the grains' mean inertial force (the impulse
  // above). The compression ends on its criteria, not at rest: a dense packing near jamming
  // still rearranges in bursts. With today's rounding, over seeds 1 to 8, the two loads
  // differed by 0.001 to 0.063 P (bottom 0.927 to 1.020 P), the largest in a window where the
  // grains accelerated as a whole, so the bottom load is held to the top's within 0.1 P (and
  // so to P within 0.13), no longer to P within 0.03.
  EXPECT_NEAR(bottom, top, 0.1);
  // The sample's mean vertical stress against the mean of the loads that hold it: 0.1 to
  // 1.2 % apart over those seeds (time means, today's rounding).
  EXPECT_NEAR(mean.syy / (0.5 * (top + bottom)), 1.0, 0.02);
  // The barostat on the period brings sigma_xx to P as well: close to isotropic.
  EXPECT_NEAR(mean.sxx / mean.syy, 1.0, 0.1);
  const Frame& f = d.compressed;
  EXPECT_GT(solid_fraction(f), 0.75);
  EXPECT_LT(solid_fraction(f), 0.87);
}

// The wall's measured motion, not the value the protocol imposes: its displacement over the
// shear against the reported strains and the target, and the inertial number it makes with the
// grain sizes of the frame and the pressure the rows measured.
void wall_velocity_follows_the_inertial_number() {
  const ShearedDisks& d = sheared_disks();
  const RunParams p = disks_params();
  const Frame& f = d.compressed;
  const double h0 = f.height();
  ASSERT_GE(d.wall.size(), 10u);
  const WallSample& first = d.wall.front();
  const WallSample& last = d.wall.back();
  // Every row's strain is the wall's displacement since the start over the initial height (the
  // frame's at the end of the compression, 9e-7 from the one at the start of the shear; a wall that
  // lagged by half a step would be 1.2e-5 off).
  for (const WallSample& w : d.wall)
    EXPECT_NEAR(w.strain, (w.x - first.x) / h0, 1e-6) << "at time " << w.time;
  // The wall went the whole way: the target strain, to within half a step of its travel.
  const double velocity = (last.x - first.x) / (last.time - first.time);
  EXPECT_NEAR(last.x - first.x, p.target_strain * h0, 0.5 * velocity * p.time_step + 1e-6);
  // The inertial number from what was measured: gamma_dot <d> / sqrt(p / rho), <d> the number
  // mean of the frame's sizes, p the mean of the rows past the start.
  double mean_d = 0.0;
  for (const double dd : f.diameter)
    mean_d += dd;
  mean_d /= static_cast<double>(f.grains());
  double p_sum = 0.0;
  int rows = 0;
  for (const SeriesRow& r : d.run->series())
    if (r.strain > 0.1) p_sum += r.p, ++rows;
  const double measured = velocity / h0 * mean_d / std::sqrt(p_sum / rows);
  std::printf(
      "wall velocity %.9f (imposed %.9f), h0 %.9f (shear start %.9f), measured I %.5f "
      "(target %.5f)\n",
      velocity, d.run->wall_velocity(), h0, d.run->initial_height(), measured, p.inertial_number);
  EXPECT_NEAR(measured / p.inertial_number, 1.0, 0.05);
}

void steady_stress_balances_the_wall_forces() {
  const SimpleShear& run = *sheared_disks().run;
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
  // The run's own check (SeriesRow::balance_*): each row's difference over P, with the xy
  // component itself, whose traction is the wall's (the symmetric part above is off by the
  // glued layers' yx share, hence the 8 %).
  for (const SeriesRow& r : run.series()) {
    EXPECT_DOUBLE_EQ(r.balance_yy, (r.syy - r.wall_normal) / run.params().pressure);
    EXPECT_GE(r.unbalanced_mean, 0.0);
    EXPECT_GE(r.unbalanced_max, r.unbalanced_mean);
    EXPECT_GE(r.capped_fraction, 0.0);
    EXPECT_LE(r.capped_fraction, 1.0);
  }
  const SteadyState st = run.steady_state();
  std::printf(
      "steady balance: yy %+.4f +- %.4f, xy %+.4f +- %.4f; unbalanced force %.4f (largest "
      "%.4f); capped %.4f\n",
      st.balance_yy.mean, st.balance_yy.std, st.balance_xy.mean, st.balance_xy.std,
      st.unbalanced_mean.mean, st.unbalanced_max.mean, st.capped_fraction);
  EXPECT_LT(std::abs(st.balance_yy.mean), 0.03);
  EXPECT_LT(std::abs(st.balance_xy.mean), 0.03);
  EXPECT_GT(st.unbalanced_mean.mean, 0.0);  // a flow: the grains accelerate
  EXPECT_LT(st.unbalanced_mean.mean, 0.5);
  EXPECT_EQ(st.capped_fraction, 0.0);
  for (const HealthIssue& i : run.health().issues())
    EXPECT_NE(i.check, "balance") << i.message;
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
  const SteadyState s = sheared_disks().run->steady_state();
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
