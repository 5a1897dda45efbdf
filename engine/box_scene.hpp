// A ready-made scene for demos, benchmarks and tests: grains of a polydisperse, elongated mix
// in a box periodic in x, between a fixed bottom wall and a top wall pushed down by a pressure.
//
// The grains are laid out without overlap in rows of similar sizes, nearly flat; stepping the
// world then lets the top wall push them into a dense packing. Sizes are uniform by area between
// dmin = dmean (1 - S) and dmax = dmean (1 + S); the elongation grows linearly with size from
// lambda_min to lambda_max (the study's case A). The study's runs draw and deposit their own
// samples (protocol/sample.hpp, protocol/deposition.hpp); this is a fixture, kept small and
// deterministic.
#pragma once

#include <cstdint>

#include "engine/world.hpp"

namespace granular {

struct BoxSceneOptions {
  int grains = 400;
  double size_span = 0.5;  // S
  double lambda_min = 1.0;
  double lambda_max = 5.0;
  // The elongation grows linearly with the size from lambda_min to lambda_max (the study's
  // case A, large grains elongated); true makes it fall instead (case B, large grains round).
  bool elongation_falls = false;
  double friction = 0.4;
  double pressure = 1.0;
  double aspect = 1.0;           // period length / expected packed height
  double wall_mass_ratio = 1.0;  // mass of each wall / total grain mass (density 1)
  std::uint64_t seed = 1;
};

struct BoxScene {
  World world;
  BodyId bottom, top;
  double period;
  double grain_area;  // total area of the grains
};

// Settings are taken as given, except the period, which the scene sets.
BoxScene build_box_scene(const BoxSceneOptions& options, Settings settings);

// Solid fraction: grain area over the area between the walls.
double solid_fraction(const BoxScene& scene);

}  // namespace granular
