// A sample too narrow for its grains. The compression's barostat shrinks the period of a small
// sample of a wide size span; before it was held at a floor, 7 runs of a 40-run campaign of
// small samples (bench/protocol_campaign.cpp) stopped with the engine's refusal of a grain
// longer than half the period. This one (50 grains, S 0.95, case A, lambda up to 2, I 0.1) is
// one of them: it must now end its shear, with run health warning that the period was held
// and the sample is thin — a result no one should take at face value, and the warnings say so.
#include <gtest/gtest.h>

#include <string>

#include "protocol/simple_shear.hpp"

namespace granular {
namespace {

bool has_warning(const RunHealth& h, const std::string& check) {
  for (const HealthIssue& i : h.issues())
    if (i.check == check && !i.fatal) return true;
  return false;
}

TEST(SmallCell, PeriodHeldAtItsFloorAndTheRunWarned) {
  RunParams p;
  p.shape_case = ShapeCase::A;
  p.size_span = 0.95;
  p.lambda_max = 2.0;
  p.particles = 50;
  p.seed = 181;
  p.inertial_number = 0.1;
  p.tolerance = 1e-4;
  p.target_strain = 0.1;
  p.output_every_strain = 0.005;
  p.checkpoint_every_strain = 0.1;
  SimpleShear run(p);
  const CompressionReport c = run.compress(15000);
  EXPECT_GT(run.period_floor_steps(), 0);
  // Never below the floor, and so never narrower than the broad phase accepts (the run would
  // have thrown).
  EXPECT_GE(c.period, run.period_floor() * (1.0 - 1e-9));
  ASSERT_TRUE(run.shear(ShearObserver{}));
  EXPECT_FALSE(run.health().failed());
  EXPECT_TRUE(has_warning(run.health(), "period_floor"));
  EXPECT_TRUE(has_warning(run.health(), "thin_sample"));
}

}  // namespace
}  // namespace granular
