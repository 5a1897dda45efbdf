// The benchmarks' and tests' box scene (engine/box_scene.hpp): the elongation of its grains
// against their size, growing (the study's case A) or falling (case B), and a period of at
// least 2.5 longest grains.
#include "engine/box_scene.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "engine/world.hpp"

namespace granular {
namespace {

struct Drawn {
  double min_d = 1e300, max_d = 0.0, longest = 0.0;
  int grains = 0;
  double worst = 0.0;  // largest |lambda - the expected lambda of its size|
};

Drawn drawn(const BoxScene& scene, const BoxSceneOptions& o) {
  const ContactorTable& c = scene.world.contactors();
  const double dmin = 1.0 - o.size_span, dmax = 1.0 + o.size_span;
  Drawn out;
  for (ContactorId k = 0; k < c.size(); ++k) {
    if (c.kind[k] == ShapeKind::Wall) continue;
    const double d = 2.0 * c.radius[k];
    const double lambda = 1.0 + 2.0 * c.half_length[k] / d;
    const double u = (d - dmin) / (dmax - dmin);
    const double expected =
        o.lambda_min + (o.elongation_falls ? 1.0 - u : u) * (o.lambda_max - o.lambda_min);
    out.worst = std::max(out.worst, std::abs(lambda - expected));
    out.min_d = std::min(out.min_d, d);
    out.max_d = std::max(out.max_d, d);
    out.longest = std::max(out.longest, d * lambda);
    ++out.grains;
  }
  return out;
}

TEST(BoxScene, ElongationGrowsWithSizeOrFallsWithIt) {
  BoxSceneOptions o;
  o.grains = 300;
  o.size_span = 0.5;
  o.lambda_min = 1.0;
  o.lambda_max = 5.0;
  for (const bool falls : {false, true}) {
    o.elongation_falls = falls;
    const BoxScene scene = build_box_scene(o, Settings{});
    const Drawn g = drawn(scene, o);
    EXPECT_EQ(g.grains, o.grains);
    EXPECT_LT(g.worst, 1e-9) << (falls ? "falling" : "growing");
    // The sizes span the range, so both ends of the elongation are drawn.
    EXPECT_LT(g.min_d, 0.6);
    EXPECT_GT(g.max_d, 1.4);
    // Growing, the longest grain is about the largest one, 1.5 x 5; falling, the longest is
    // d (5 - 4 (d - 0.5)) at its best size, 0.875 x 3.5 (about 3.06).
    if (falls)
      EXPECT_LT(g.longest, 3.07);
    else
      EXPECT_GT(g.longest, 6.5);
    EXPECT_GE(scene.period, 2.5 * (g.longest + 0.5) * (1.0 - 1e-12));
  }
}

}  // namespace
}  // namespace granular
