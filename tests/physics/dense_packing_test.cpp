// A dense packing under wall pressure: the box scene (300 grains, sizes span S = 0.5,
// elongation 1 to 3, friction 0.4) compressed by the top wall under pressure 1, no gravity.
//
// Checks: every NLGS solve converges, from the first step to the last; once the packing has
// settled the top wall stands still and the interpenetration stays below 1e-3 dmin.
//
// Choice of the window. The top wall starts just above the loose layout and falls onto it
// (it reaches about 0.4 in speed before the packing stops it). The contacts made in that
// transient close fastest, so they take the deepest overlaps (up to dt/2 times the closing
// speed, see collision_test), and the scheme never pushes an existing overlap out (nlgs.hpp):
// such an overlap only goes when its contact opens again. The penetration bound is therefore
// checked on a steady window once the wall has come to rest; the transient's maximum (about
// 1e-3 at dt = 2e-3 for this scene; it depends on the impact speed, i.e. on the layout and the
// wall mass) is printed only.
//
// Scene options, chosen for a short test: aspect 4 (a box four times wider than high, so
// force chains are about ten grains long and the wall travels little), and walls of 5 % of the
// grain mass. With walls as heavy as all the grains together (wall_mass_ratio 1) NLGS hits its
// 10000-sweep cap on some steps, also once the packing has settled (8 of 3500 steps, residual
// up to 40 times the tolerance), presumably because the heavy wall ties its ~50 contacts into
// one slow mode that Gauss-Seidel resolves badly. Reported, not tested here.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "engine/box_scene.hpp"

namespace granular {
namespace {

BoxSceneOptions packing_options() {
  BoxSceneOptions o;
  o.grains = 300;
  o.size_span = 0.5;
  o.lambda_min = 1.0;
  o.lambda_max = 3.0;
  o.friction = 0.4;
  o.pressure = 1.0;
  o.aspect = 4.0;
  o.wall_mass_ratio = 0.05;
  o.seed = 3;
  return o;
}

Settings packing_settings() {
  Settings s;
  s.time_step = 2e-3;
  s.tolerance = 1.666e-4;
  return s;
}

TEST(DensePacking, SettlesUnderWallPressureWithConvergedStepsAndSmallOverlaps) {
  BoxScene scene = build_box_scene(packing_options(), packing_settings());
  World& w = scene.world;
  ASSERT_EQ(w.bodies().size(), 302u);  // 300 grains and two walls
  ASSERT_TRUE(w.has_rcr());
  const BodyTable& b = w.bodies();

  // Compression: until the top wall has moved less than 1e-3 over the last 250 steps (0.5
  // time units, about half a grain's inertial time at this pressure), within a cap.
  constexpr int kCap = 4000, kStill = 250, kWindow = 500;
  std::vector<double> top_y;
  double transient_pen = 0.0;
  int settled_at = -1, not_converged = 0;
  for (int k = 0; k < kCap && settled_at < 0; ++k) {
    const StepReport r = w.step();
    if (!r.converged) ++not_converged;
    transient_pen = std::max(transient_pen, r.max_penetration);
    top_y.push_back(b.position[scene.top].y());
    if (k >= kStill && std::abs(top_y[k] - top_y[k - kStill]) < 1e-3 && r.contacts > 300)
      settled_at = k + 1;
  }
  ASSERT_GT(settled_at, 0) << "the packing did not settle within " << kCap << " steps";
  EXPECT_EQ(not_converged, 0) << "the contact solve hit its cap during compression";
  const double phi_settled = solid_fraction(scene);

  // Steady window.
  const double y0 = b.position[scene.top].y();
  double window_pen = 0.0, max_vy = 0.0, max_drift = 0.0, mean_pen = 0.0;
  int max_iterations = 0, min_contacts = 1 << 30;
  for (int k = 0; k < kWindow; ++k) {
    const StepReport r = w.step();
    EXPECT_TRUE(r.converged) << "step " << r.step << ": residual " << r.residual;
    window_pen = std::max(window_pen, r.max_penetration);
    mean_pen = std::max(mean_pen, r.mean_penetration);
    max_iterations = std::max(max_iterations, r.iterations);
    min_contacts = std::min(min_contacts, r.contacts);
    max_vy = std::max(max_vy, std::abs(b.velocity[scene.top].y()));
    max_drift = std::max(max_drift, std::abs(b.position[scene.top].y() - y0));
  }
  const double phi = solid_fraction(scene);
  std::printf(
      "[dense] settled at step %d (phi %.4f), transient max penetration %.3g; window: max "
      "penetration %.3g (largest mean %.3g), top wall drift %.3g, max |vy| %.3g, phi "
      "%.4f, max NLGS sweeps %d, min contacts %d\n",
      settled_at, phi_settled, transient_pen, window_pen, mean_pen, max_drift, max_vy, phi,
      max_iterations, min_contacts);

  EXPECT_LT(window_pen, 1e-3);
  EXPECT_LT(mean_pen, 2e-4);
  // The wall stands still: it moves by less than 1e-3 (1e-4 of the sample height) over 1 time
  // unit. It still rattles on the grains below it (about 1e-2 in speed, back and forth), which
  // stays well below its speed when it fell onto the packing (0.4).
  EXPECT_LT(max_drift, 1e-3);
  EXPECT_LT(max_vy, 3e-2);
  // A dense packing of elongated grains: well above the loose layout, and a contact network
  // (more than one contact per grain).
  EXPECT_GT(phi, 0.78);
  EXPECT_LT(phi, 0.9);
  EXPECT_GT(min_contacts, 300);
  // The wall pressure is carried by the packing: the wall is held at rest, so the contacts
  // on it sum to the applied force.
  std::vector<ContactRecord> rec;
  w.contact_records(rec);
  double on_top = 0.0;
  for (const ContactRecord& c : rec)
    if (c.body_b == scene.top || c.body_a == scene.top) on_top += c.fn;
  const double applied = packing_options().pressure * scene.period;
  std::printf("[dense] force on the top wall %.6g, applied %.6g\n", on_top, applied);
  EXPECT_NEAR(on_top, applied, 0.01 * applied);
}

}  // namespace
}  // namespace granular
