// The study protocol (SimpleShear: deposition, isotropic compression, a little simple shear)
// at the edges of its parameter space: elongation up to 10, size span up to 0.95, friction 0
// and 1, a time step ten times the default, inertial number 0.1, a very dense packing
// compressed at high pressure, and an NLGS sweep cap far too low to converge.
//
// Each case checks, at every hook of the run (stability_support.hpp): a finite state and
// finite, admissible contact forces; every grain between the walls and inside the period; the
// interpenetration and the kinetic energy below their bounds; and that the steps whose NLGS hit
// its cap are reported as such (StepReport::converged, RunStats::steps_not_converged) while
// the run goes on to its target strain with a finite time series.
//
// Interpenetration bound. With theta = 0.5 a contact that closes at speed u keeps an overlap of
// about (1 - theta) dt u (docs/engine.md): the first half of the next step is taken at the
// approach velocity, and the scheme never pushes an overlap out. The speeds of a protocol run
// are set by the pressure, u ~ sqrt(P / rho) (the wall's and the barostat's transients in
// compression reach about that), so a stable run keeps its overlaps at a few (1 - theta) dt
// sqrt(P / rho), whatever the grain size; an unstable one lets grains pass into one another,
// overlaps of the order of dmin. The bound is
//   max(0.05, 5 (1 - theta) dt sqrt(P / rho) / dmin)   (relative to dmin)
// five times the closing overlap at the reference speed, and never below 0.05 dmin: 0.05 at
// the defaults (S = 0.5, dmin = 0.5: the formula gives 0.01), 0.1 at S = 0.95 (dmin = 0.05),
// at dt = 2e-2 and at P = 100. The measured maxima (docs/accuracy.md) are 1.4 (S = 0.95) to 20
// times below.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include "tests/stability/stability_support.hpp"

namespace granular {
namespace {

using stability::ShearWatch;
using stability::sized;

// The reference sample of the group: case A, S = 0.5, lambda 1 to 3, friction 0.4, sheared at
// I = 1e-2 (ten times the study's, so a little strain takes few steps).
RunParams base_params() {
  RunParams p;
  p.shape_case = ShapeCase::A;
  p.particles = sized(150, 500);
  p.size_span = 0.5;
  p.lambda_min = 1.0;
  p.lambda_max = 3.0;
  p.inertial_number = 1e-2;
  p.target_strain = sized(0.02, 0.05);
  p.output_every_strain = 0.005;
  p.checkpoint_every_strain = 1.0;
  p.seed = 5;
  return p;
}

struct CaseResult {
  CompressionReport compression;
  std::int64_t shear_steps = 0, shear_not_converged = 0;
  double max_penetration = 0.0, max_kinetic = 0.0;
  std::vector<SeriesRow> series;
  bool health_failed = false;
};

bool series_finite(const SeriesRow& r) {
  for (double v : {r.strain, r.time, r.solid_fraction, r.sxx, r.syy, r.sxy, r.p, r.q, r.q_over_p,
                   r.coordination, r.floating_fraction, r.wall_normal, r.wall_shear,
                   r.nlgs_residual, r.max_penetration, r.kinetic_energy})
    if (!std::isfinite(v)) return false;
  return true;
}

double penetration_bound(const RunParams& p, double dmin) {
  return std::max(0.05, 5.0 * (1.0 - p.theta) * p.time_step * std::sqrt(p.pressure) / dmin);
}

// Builds, compresses (within `compress_steps`) and shears the sample, checking it throughout.
CaseResult run_case(const std::string& name, const std::string& settings, const RunParams& p,
                    std::int64_t compress_steps) {
  CaseResult out;
  SimpleShear run(p);
  ShearWatch watch(run, name, penetration_bound(p, run.world().dmin()));
  out.compression = watch.compress(compress_steps);
  EXPECT_TRUE(watch.failure) << "compression: " << watch.failure.message();
  EXPECT_FALSE(out.compression.stopped);
  EXPECT_TRUE(std::isfinite(out.compression.p) && std::isfinite(out.compression.solid_fraction) &&
              std::isfinite(out.compression.sxx_over_syy));
  if (!watch.failure || out.compression.stopped) return out;
  const std::int64_t not_converged_before = run.world().stats().steps_not_converged;
  const std::int64_t steps_before = run.world().stats().steps;
  EXPECT_TRUE(watch.shear()) << "the shear stopped before its target strain";
  EXPECT_TRUE(watch.failure) << "shear: " << watch.failure.message();
  const RunStats& stats = run.world().stats();
  // Every shear step was seen once, and the counter holds exactly the steps reported as not
  // converged.
  EXPECT_EQ(watch.shear_steps, stats.steps - steps_before);
  EXPECT_EQ(watch.shear_not_converged, stats.steps_not_converged - not_converged_before);
  // The wall's measured travel over the height is the target strain, to within half a step.
  EXPECT_NEAR(watch.wall_travel / watch.h0, p.target_strain,
              0.5 * run.wall_velocity() * p.time_step / watch.h0 + 1e-6);
  std::printf("[shear] %s: max KE %.4g, bound E0 + M v^2 / 2 = %.4g, M v^2 / 6 = %.4g\n",
              name.c_str(), watch.shear_max_kinetic, watch.shear_kinetic_bound, watch.flow_energy);
  for (const SeriesRow& r : run.series())
    EXPECT_TRUE(series_finite(r)) << "series row at strain " << r.strain << " is not finite";
  out.shear_steps = watch.shear_steps;
  out.shear_not_converged = watch.shear_not_converged;
  out.max_penetration = watch.env.max_penetration;
  out.max_kinetic = watch.env.max_kinetic;
  out.series = run.series();
  out.health_failed = run.health().failed();
  std::ostringstream s;
  s << settings << ", N " << p.particles << ", strain " << p.target_strain << ", compression "
    << out.compression.steps << " steps (" << (out.compression.reached ? "reached" : "not reached")
    << ", nu " << out.compression.solid_fraction << ", p " << out.compression.p << ")";
  // The envelope's kinetic energy is the whole run's maximum, the compression's: its bound is P V0.
  stability::Bounds whole = watch.bounds;
  whole.kinetic = std::max(watch.compression_kinetic_bound, watch.shear_kinetic_bound);
  watch.env.print(run.world(), s.str(), whole);
  return out;
}

// Elongation up to 10. The engine needs every grain narrower than half the period, and the
// deposition makes the period at least 3 times the longest grain, room for the 10-30 % the
// barostat shrinks it by in compression (a period shrinking below that ends with the broad
// phase's refusal: DegenerateContacts, PeriodShrinkingBelowTwiceAGrainEndsWithAClearError).
// Reduced: S = 0 (longest 10), 200 grains, period ~30; full: S = 0.5, 1000 grains, period 47
// against a longest grain of 15.
TEST(ProtocolExtremes, ElongationTen) {
  RunParams p = base_params();
  p.size_span = sized(0.0, 0.5);
  p.particles = sized(200, 1000);
  p.lambda_max = 10.0;
  run_case("lambda 1-10",
           sized<std::string>("case A, S 0, lambda 1-10", "case A, S 0.5, lambda 1-10"), p,
           sized(3000, 10000));
}

// S = 0.95: dmax / dmin = 39, dmin = 0.05. Case B (the large grains round, the small ones
// elongated up to 3), so the longest grain is 2.2 and the period (set by the sample size) is
// 4 (reduced, 300 grains) to 8 (full, 1000 grains) times it; case A at S = 0.95 puts grains
// 5.8 long in a period of 9-15 below 2000 grains (see ElongationTen). Tiny grains among large
// ones make the NLGS slow (1000-4000 sweeps a step), so the reduced run is short.
TEST(ProtocolExtremes, SizeSpanZeroNinetyFive) {
  RunParams p = base_params();
  p.shape_case = ShapeCase::B;
  p.size_span = 0.95;
  p.particles = sized(300, 1000);
  p.target_strain = sized(0.01, 0.03);
  run_case("S 0.95", "case B, S 0.95 (dmax/dmin 39), lambda 3-1", p, sized(1200, 5000));
}

TEST(ProtocolExtremes, FrictionZero) {
  RunParams p = base_params();
  p.friction = 0.0;
  p.wall_friction = 0.4;  // the walls still drag the sample
  run_case("mu 0", "mu 0 (walls 0.4), S 0.5, lambda 1-3", p, sized(2500, 10000));
}

TEST(ProtocolExtremes, FrictionOne) {
  RunParams p = base_params();
  p.friction = 1.0;
  p.wall_friction = 1.0;
  run_case("mu 1", "mu 1 (walls 1), S 0.5, lambda 1-3", p, sized(2500, 10000));
}

// dt = 2e-2, ten times RunParams' default: closing overlaps ten times larger.
TEST(ProtocolExtremes, TimeStepTenTimesTheDefault) {
  RunParams p = base_params();
  p.time_step = 10.0 * RunParams{}.time_step;
  p.target_strain = sized(0.1, 0.3);
  run_case("dt x10", "dt 2e-2, S 0.5, lambda 1-3", p, sized(400, 2000));
}

// I = 0.1: the wall moves at 0.1 h0 per time unit, a collisional flow.
TEST(ProtocolExtremes, InertialNumberZeroPointOne) {
  RunParams p = base_params();
  p.inertial_number = 0.1;
  p.target_strain = sized(0.2, 1.0);
  run_case("I 0.1", "I 0.1, S 0.5, lambda 1-3", p, sized(2500, 10000));
}

// A very dense packing: frictionless disks (the densest random packing) compressed at P = 100
// with the default time step, so dt is ten times coarser in the time unit of the pressure,
// d sqrt(rho / P); speeds scale as sqrt(P) = 10, and so do closing overlaps.
TEST(ProtocolExtremes, VeryDenseHighPressure) {
  RunParams p = base_params();
  p.lambda_max = 1.0;
  p.friction = 0.0;
  p.wall_friction = 0.4;
  p.pressure = 100.0;
  const CaseResult r = run_case("dense P 100", "disks, mu 0, S 0.5, P 100", p, sized(3000, 10000));
  // It is dense: frictionless disks pack at about 0.84; a loose state would be below 0.8.
  EXPECT_GT(r.compression.solid_fraction, 0.8);
}

// max_iterations = 5: no step with contact forces can meet the tolerance. The run must go on
// to its target strain, report every such step as not converged, count them in RunStats, log
// the warning, and keep a finite state. Overlaps creep by the unconverged velocity error; the
// bound stays the default one.
TEST(ProtocolExtremes, IterationCapTooLowToConverge) {
  // Capture the engine's warnings.
  std::ostringstream log;
  auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(log);
  auto logger = std::make_shared<spdlog::logger>("stability", sink);
  auto previous = spdlog::default_logger();
  spdlog::set_default_logger(logger);

  RunParams p = base_params();
  p.max_iterations = 5;
  const CaseResult r =
      run_case("max_iterations 5", "max_iterations 5, S 0.5, lambda 1-3", p, sized(2000, 10000));
  spdlog::set_default_logger(previous);

  // Every shear step has contact forces in a packing under pressure, so none converges.
  EXPECT_GT(r.shear_steps, 0);
  EXPECT_EQ(r.shear_not_converged, r.shear_steps);
  const std::string text = log.str();
  EXPECT_NE(text.find(") hit its cap of 5 sweeps"), std::string::npos) << text;
  std::printf("[cap] shear steps %lld, not converged %lld\n", (long long)r.shear_steps,
              (long long)r.shear_not_converged);
}

// The reference sample over seeds and NLGS tolerances: each compression must meet its criteria
// within its budget, and the shear must keep the sample dense and its wall loaded, besides the
// checks of every case. One seed and the default tolerance were all the cases above had.
struct SeedTolerance {
  std::uint64_t seed;
  double tolerance;
};

void PrintTo(const SeedTolerance& c, std::ostream* os) {
  *os << "seed " << c.seed << ", tolerance " << c.tolerance;
}

class ProtocolSeeds : public ::testing::TestWithParam<SeedTolerance> {};

TEST_P(ProtocolSeeds, CompressionReachedDenseAndLoaded) {
  RunParams p = base_params();
  p.seed = GetParam().seed;
  p.tolerance = GetParam().tolerance;
  std::ostringstream name;
  name << "seed " << p.seed << ", tolerance " << p.tolerance;
  const CaseResult r = run_case(name.str(), "case A, S 0.5, lambda 1-3, " + name.str(), p, 20000);
  EXPECT_TRUE(r.compression.reached) << "after " << r.compression.steps << " steps";
  EXPECT_NEAR(r.compression.solid_fraction, 0.8, 0.06);
  ASSERT_FALSE(r.series.empty());
  for (std::size_t i = 1; i < r.series.size(); ++i) {
    const SeriesRow& row = r.series[i];
    EXPECT_GT(row.solid_fraction, r.compression.solid_fraction - 0.03)
        << "at strain " << row.strain;
    EXPECT_GT(row.wall_normal, 0.5 * p.pressure) << "at strain " << row.strain;
  }
  EXPECT_FALSE(r.health_failed);
}

INSTANTIATE_TEST_SUITE_P(SeedsAndTolerances, ProtocolSeeds,
                         ::testing::Values(SeedTolerance{1, 1e-2}, SeedTolerance{2, 1e-2},
                                           SeedTolerance{3, 1e-2}, SeedTolerance{1, 1e-4},
                                           SeedTolerance{2, 1e-4}, SeedTolerance{3, 1e-4}),
                         [](const ::testing::TestParamInfo<SeedTolerance>& param_info) {
                           return "Seed" + std::to_string(param_info.param.seed) +
                                  (param_info.param.tolerance < 1e-3 ? "Tolerance1em4"
                                                                     : "Tolerance1em2");
                         });

}  // namespace
}  // namespace granular
