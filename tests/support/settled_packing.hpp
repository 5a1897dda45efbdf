// The contact solvers' test scene and its measures: a dense packing of elongated grains
// (lambda 1 to 3) settled under gravity between a fixed floor and a top wall free in y,
// periodic in x, as a world snapshot; and how far one solve's forces and velocities are from
// another's.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "engine/box_scene.hpp"
#include "engine/world.hpp"

namespace granular::testing {

// The snapshot of `grains` grains (seed `seed`) after `steps` steps of settling.
inline std::string settled_packing(std::uint64_t seed, int steps, int grains = 300) {
  Settings s;
  s.time_step = 2e-3;
  s.tolerance = 1.666e-4;
  s.gravity = Vec2(0.0, -1.0);
  BoxSceneOptions o;
  o.grains = grains;
  o.aspect = 3.0;
  o.lambda_max = 3.0;
  o.wall_mass_ratio = 0.05;
  o.seed = seed;
  BoxScene scene = build_box_scene(o, s);
  for (int k = 0; k < steps; ++k)
    scene.world.step();
  std::ostringstream out;
  scene.world.save(out);
  return out.str();
}

// A world loaded from such a snapshot, solving with `solver` to `tolerance` under `cap` passes
// (and the accelerated solve's hot rows, engine/hot_rows.hpp, at `hot_rows`).
inline World load_settled(const std::string& bytes, ContactSolver solver, double tolerance, int cap,
                          double hot_rows = 0.0) {
  std::istringstream in(bytes);
  World w = World::load(in);
  Settings s = w.settings();
  s.solver = solver;
  s.tolerance = tolerance;
  s.max_iterations = cap;
  s.hot_row_fraction = hot_rows;
  w.set_settings(s);
  return w;
}

// RMS of the force differences over the RMS force, contact by contact (the same contacts: the
// same state was stepped).
inline double force_error(const std::vector<ContactRecord>& got,
                          const std::vector<ContactRecord>& ref) {
  EXPECT_EQ(got.size(), ref.size());
  double d2 = 0.0, f2 = 0.0;
  for (std::size_t i = 0; i < std::min(got.size(), ref.size()); ++i) {
    EXPECT_EQ(got[i].a, ref[i].a);
    EXPECT_EQ(got[i].b, ref[i].b);
    d2 += std::pow(got[i].fn - ref[i].fn, 2) + std::pow(got[i].ft - ref[i].ft, 2);
    f2 += ref[i].fn * ref[i].fn + ref[i].ft * ref[i].ft;
  }
  return std::sqrt(d2 / f2);
}

// RMS of the velocity differences over the RMS velocity, body by body.
inline double velocity_error(const World& got, const World& want) {
  const BodyTable& g = got.bodies();
  const BodyTable& w = want.bodies();
  double d2 = 0.0, v2 = 0.0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    d2 += (g.velocity[i] - w.velocity[i]).squaredNorm();
    v2 += w.velocity[i].squaredNorm();
  }
  return std::sqrt(d2 / v2);
}

}  // namespace granular::testing
