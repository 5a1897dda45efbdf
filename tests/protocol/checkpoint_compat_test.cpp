// A shear checkpoint written before the rows carried the solve's own checks (format 2, its
// world snapshot at version 3) still loads and shears: the sample of the accuracy harness's
// smoke scene (60 grains, case A, S 0.5, I 1e-2, seed 1), compressed by that earlier build.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>

#include "protocol/simple_shear.hpp"

namespace granular {
namespace {

TEST(ShearCheckpoint, AFormatTwoCheckpointStillLoadsAndShears) {
  const std::string path =
      std::string(GRANULAR_SOURCE_DIR) + "/tests/protocol/data/compressed_v2.chk";
  std::ifstream in(path, std::ios::binary);
  ASSERT_TRUE(in) << path;
  RunParams p;
  p.shape_case = ShapeCase::A;
  p.size_span = 0.5;
  p.particles = 60;
  p.seed = 1;
  p.inertial_number = 1e-2;
  p.target_strain = 0.1;
  p.output_every_strain = 0.005;
  p.checkpoint_every_strain = 1e9;
  SimpleShear run = SimpleShear::load_checkpoint(in, p);
  // Saved at the start of the shear, with its first row: the row reads as it was, its solve
  // checks unknown (NaN).
  EXPECT_EQ(run.phase(), ShearPhase::Shearing);
  EXPECT_TRUE(run.compression().reached);
  ASSERT_EQ(run.series().size(), 1u);
  const SeriesRow first = run.series()[0];
  EXPECT_GT(first.solid_fraction, 0.7);
  EXPECT_GT(first.p, 0.5);
  EXPECT_TRUE(std::isnan(first.balance_yy));
  EXPECT_TRUE(std::isnan(first.capped_fraction));
  run.retune_solver(2e-3, 1e-3, 10000, ContactSolver::Anderson);
  ASSERT_TRUE(run.shear({}));
  ASSERT_GT(run.series().size(), 10u);
  EXPECT_EQ(run.series()[0].solid_fraction, first.solid_fraction);
  for (std::size_t k = 1; k < run.series().size(); ++k) {
    EXPECT_TRUE(std::isfinite(run.series()[k].balance_yy)) << k;
    EXPECT_TRUE(std::isfinite(run.series()[k].unbalanced_mean)) << k;
  }
  EXPECT_GT(run.steady_state().solid_fraction.mean, 0.7);
}

}  // namespace
}  // namespace granular
