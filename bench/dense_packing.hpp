// Dense, sheared packings for the benchmarks, prepared once per process and copied per use.
#pragma once

#include "engine/box_scene.hpp"

namespace granular::bench {

struct PackingSpec {
  int grains = 1000;
  double size_span = 0.5;
  double lambda_max = 5.0;  // 1 gives a disks-only packing
  double friction = 0.4;
  bool case_b = false;  // the elongation falls with size (large grains round) instead of growing
};

// A packing of spec.grains grains compressed under pressure 1 between walls (periodic in x),
// then sheared for 100 steps at inertial number 1e-3 with the top wall driven sideways.
// The scene's settings are the study's: dt 2e-3, tolerance 1.666e-4, Quad norm.
const BoxScene& dense_sheared_packing(const PackingSpec& spec);

// The settings the packings are sheared with.
Settings study_settings();

}  // namespace granular::bench
