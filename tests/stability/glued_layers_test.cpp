// The two glued layers of the shear phase never reach each other.
//
// At the start of the shear the grains touching each wall are glued to it, so the bottom and
// the top layer become two rigid bodies whose relative x motion is imposed. A 100-grain case-A
// sample at S = 0.6 (grains up to 8 long in a sample 7.8 high) once had a grain glued to the
// bottom touching one glued to the top across the sample: the solve could not slow either
// body, pushed the top wall up at 40 times the shear velocity, and the run went on from nu
// 0.80 to nu 0.19 in 0.04 of strain with its wall unloaded, to be reported as a result. This
// study is the regression case: it must stay dense and keep its wall loaded throughout.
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

class GluedLayers : public ::testing::TestWithParam<ContactSolver> {};

TEST_P(GluedLayers, SampleWithAGrainSpanningItStaysDenseAndLoaded) {
  RunParams p = fault_run();
  p.solver_method = GetParam();
  SimpleShear run(p);
  const CompressionReport c = run.compress();
  // Its period would shrink below twice its longest grain (8 long), so it is held there: the
  // compression cannot meet its criteria, and run health says so.
  EXPECT_GT(run.period_floor_steps(), 0);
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

  double min_nu = 1.0, min_wall = std::numeric_limits<double>::infinity(), max_ke = 0.0;
  ShearObserver obs;
  obs.on_row = [&](const SeriesRow& r) {
    min_nu = std::min(min_nu, r.solid_fraction);
    min_wall = std::min(min_wall, r.wall_normal);
    max_ke = std::max(max_ke, r.kinetic_energy);
    // The top wall rises no faster than a fraction of the shear velocity.
    EXPECT_LT(std::abs(w.bodies().velocity[top].y()), run.wall_velocity()) << "strain " << r.strain;
    EXPECT_LT(std::abs(r.sxx), 20.0 * p.pressure) << "strain " << r.strain;
  };
  ASSERT_TRUE(run.shear(obs));
  EXPECT_GT(min_nu, 0.7);
  EXPECT_GT(min_wall, 0.5 * p.pressure);
  // The shear's own kinetic energy: run health's bound, 5 times that of a linear velocity
  // profile at the wall velocity (protocol/run_health.hpp), never crossed. Measured: maximum
  // 0.88 with NLGS, 1.22 with the Anderson solve (minimum nu 0.705, wall 0.74 P with NLGS); the
  // blow-up gave 1.6 within 0.01 of strain and nu 0.19.
  std::printf("%s: max KE %.3f, min nu %.3f, min wall %.3f\n", to_string(p.solver_method), max_ke,
              min_nu, min_wall);
  for (const HealthIssue& i : run.health().issues())
    EXPECT_NE(i.check, "kinetic_energy") << i.message;
  EXPECT_FALSE(run.health().failed());
}

INSTANTIATE_TEST_SUITE_P(Solvers, GluedLayers,
                         ::testing::Values(ContactSolver::Nlgs, ContactSolver::Anderson),
                         [](const ::testing::TestParamInfo<ContactSolver>& solver) {
                           return std::string(to_string(solver.param));
                         });

}  // namespace
}  // namespace granular
