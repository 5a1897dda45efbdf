// The two glued layers of the shear phase never reach each other.
//
// At the start of the shear the grains touching each wall are glued to it, so the bottom and
// the top layer become two rigid bodies whose relative x motion is imposed. A 100-grain case-A
// sample at S = 0.6 (grains up to 8 long in a sample 7.8 high) once had a grain glued to the
// bottom touching one glued to the top across the sample: the solve could not slow either
// body, pushed the top wall up at 40 times the shear velocity, and the run went on from nu
// 0.80 to nu 0.19 in 0.04 of strain with its wall unloaded, to be reported as a result. This
// study is the regression case: the blow-up must not come back, and whatever the sample does
// beyond run health's bounds must be warned of or end the run.
//
// Study validation now refuses this study (its packed cell is 1.37 longest grains wide, where
// protocol/sample.hpp asks for 2.5), so the test builds its run from the study's fields without
// validating them: the protocol must stay sound on such a sample all the same.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "protocol/simple_shear.hpp"

namespace granular {
namespace {

// The fault study: {"case": "A", "sizeSpans": [0.6], "particles": 100, "targetStrain": 0.4,
// "inertialNumber": 0.01, "seeds": [2], "solver": {"tolerance": 0.001}, "output":
// {"outputEveryStrain": 0.01, "checkpointEveryStrain": 0.05}}, every other field its default.
RunParams fault_run() {
  RunParams p;
  p.shape_case = ShapeCase::A;
  p.size_span = 0.6;
  p.particles = 100;
  p.target_strain = 0.4;
  p.inertial_number = 0.01;
  p.seed = 2;
  p.tolerance = 0.001;
  p.output_every_strain = 0.01;
  p.checkpoint_every_strain = 0.05;
  return p;
}

// The vertical extent [low, high] of every contactor carried by `body`, from the bodies' state.
struct Extent {
  double low = std::numeric_limits<double>::infinity();
  double high = -std::numeric_limits<double>::infinity();
  int grains = 0;
};

Extent grains_of(const World& w, BodyId body) {
  const ContactorTable& c = w.contactors();
  const BodyTable& b = w.bodies();
  Extent e;
  for (ContactorId k = 0; k < c.size(); ++k) {
    if (c.kind[k] == ShapeKind::Wall || c.body[k] != body) continue;
    const double angle = b.angle[body] + c.angle_offset[k];
    const Vec2 centre =
        b.position[body] + rotate(c.offset[k], std::cos(b.angle[body]), std::sin(b.angle[body]));
    const double half = c.radius[k] + c.half_length[k] * std::abs(std::sin(angle));
    e.low = std::min(e.low, centre.y() - half);
    e.high = std::max(e.high, centre.y() + half);
    ++e.grains;
  }
  return e;
}

struct Variant {
  ContactSolver solver;
  double tolerance;
};

class GluedLayers : public ::testing::TestWithParam<Variant> {};

// The sample is tiny for its grains, so its flow is chaotic: a change of the tolerance by 10 %
// or of the solver gives another trajectory, and its fluctuations (the top wall leaving the
// sample for a while, kinetic energy bursts) come and go from one trajectory to the next. The
// test runs several and asks of each what the blow-up did not have, with margins measured on
// them all (printed as "[glued]" lines), and that every fluctuation health's bounds catch is
// warned of.
TEST_P(GluedLayers, SampleWithAGrainSpanningItNeverBlowsUpSilently) {
  RunParams p = fault_run();
  p.solver_method = GetParam().solver;
  p.tolerance = GetParam().tolerance;
  SimpleShear run(p);
  const CompressionReport c = run.compress();
  // Its period would shrink below twice its longest grain (8 long), where it is held: the
  // compression ends at that floor or within 2 % of it (the 2 % from the one trajectory that
  // ends above the floor, 1.2 % above it). Most trajectories are held there until
  // the compression's step limit; some meet the criteria after a while at the floor, one
  // (Anderson at 1e-3, with hot rows) just above it (16.92 against 16.72) without touching it.
  std::printf("[glued] compression: %s, period %.4f (floor %.4f, held %lld of %lld steps)\n",
              c.reached ? "reached" : "not reached", c.period, run.period_floor(),
              static_cast<long long>(run.period_floor_steps()), static_cast<long long>(c.steps));
  EXPECT_GE(c.period, run.period_floor() * (1.0 - 1e-12));
  EXPECT_LT(c.period, 1.02 * run.period_floor());
  EXPECT_TRUE(c.reached || run.period_floor_steps() > 0);
  // Held at the floor, run health says so.
  if (run.period_floor_steps() > 0) {
    bool warned = false;
    for (const HealthIssue& i : run.health().issues())
      warned = warned || i.check == "period_floor";
    EXPECT_TRUE(warned);
  }
  EXPECT_FALSE(c.stopped);
  // The case still is what it was built to be: a grain touching a wall reaches the other
  // layer, and is left free.
  EXPECT_GE(run.unglued(), 1);

  // The walls' bodies: the two that carry a wall contactor.
  const World& w = run.world();
  std::vector<BodyId> walls;
  for (BodyId b = 0; b < w.bodies().size(); ++b)
    if (w.bodies().has_wall[b]) walls.push_back(b);
  ASSERT_EQ(walls.size(), 2u);
  const BodyId bottom =
      w.bodies().position[walls[0]].y() < w.bodies().position[walls[1]].y() ? walls[0] : walls[1];
  const BodyId top = bottom == walls[0] ? walls[1] : walls[0];
  const Extent low = grains_of(w, bottom), high = grains_of(w, top);
  ASSERT_GT(low.grains, 0);
  ASSERT_GT(high.grains, 0);
  EXPECT_LT(low.high, high.low) << "the glued layers overlap in height";

  double min_nu = 1.0, min_wall = std::numeric_limits<double>::infinity(), max_wall = 0.0;
  double max_ke = 0.0, max_rise = 0.0, max_sxx = 0.0;
  ShearObserver obs;
  obs.on_row = [&](const SeriesRow& r) {
    min_nu = std::min(min_nu, r.solid_fraction);
    min_wall = std::min(min_wall, r.wall_normal);
    max_wall = std::max(max_wall, r.wall_normal);
    max_ke = std::max(max_ke, r.kinetic_energy);
    max_rise = std::max(max_rise, std::abs(w.bodies().velocity[top].y()) / run.wall_velocity());
    max_sxx = std::max(max_sxx, std::abs(r.sxx) / p.pressure);
  };
  const bool sheared = run.shear(obs);
  std::printf(
      "[glued] %s tol %.2e: min nu %.3f, wall %.3f-%.3f P, max KE %.3f, top wall rise "
      "%.2f wall velocities, |sxx| %.2f P\n",
      to_string(p.solver_method), p.tolerance, min_nu, min_wall, max_wall, max_ke, max_rise,
      max_sxx);
  // The blow-up: |sxx| 1.4e18 P in the first row, nu from 0.80 to 0.19 within 0.04 of strain,
  // the top wall rising at 40 wall velocities and then unloaded. Measured over the variants
  // below: nu at least 0.62, the top wall rising at most 4.9 wall velocities, |sxx| at most
  // 12.3 P. One of them (NLGS at 1.1e-3) dilates to nu 0.62 and run health fails it: a loud
  // end, which is what health is for.
  EXPECT_GT(min_nu, 0.5);
  EXPECT_LT(max_rise, 10.0);
  EXPECT_LT(max_sxx, 100.0);
  if (!sheared) {
    ASSERT_TRUE(run.health().failed());
    std::printf("[glued] ended by run health: %s\n", describe(*run.health().failure()).c_str());
  }
  // Never silent: what leaves health's bounds is warned of (protocol/run_health.hpp).
  const auto warned = [&](const std::string& check) {
    for (const HealthIssue& i : run.health().issues())
      if (i.check == check) return true;
    return false;
  };
  if (min_wall < 0.6 * p.pressure || max_wall > 1.67 * p.pressure) {
    EXPECT_TRUE(warned("wall_load"));
  }
  if (min_nu < c.solid_fraction - 0.07) {
    EXPECT_TRUE(warned("solid_fraction"));
  }
  if (max_ke > 5.0 * run.health().flow_energy()) {
    EXPECT_TRUE(warned("kinetic_energy"));
  }
}

INSTANTIATE_TEST_SUITE_P(Solvers, GluedLayers,
                         ::testing::Values(Variant{ContactSolver::Nlgs, 0.9e-3},
                                           Variant{ContactSolver::Nlgs, 1e-3},
                                           Variant{ContactSolver::Nlgs, 1.1e-3},
                                           Variant{ContactSolver::Anderson, 0.9e-3},
                                           Variant{ContactSolver::Anderson, 1e-3},
                                           Variant{ContactSolver::Anderson, 1.1e-3}),
                         [](const ::testing::TestParamInfo<Variant>& v) {
                           return std::string(to_string(v.param.solver)) + "_tol" +
                                  std::to_string(int(std::lround(v.param.tolerance * 1e5)));
                         });

}  // namespace
}  // namespace granular
