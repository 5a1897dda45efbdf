// The parameters of one run of a study: one size span S and one seed, everything else shared
// by the study. A plain struct that maps one-to-one onto the protobuf study message
// (proto/granular/v1/study.proto); the engine never sees protobuf.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "engine/settings.hpp"

namespace granular {

// How elongation follows size (docs/protocol.md, step 1).
enum class ShapeCase : unsigned char {
  A,       // lambda grows with size: large grains elongated
  B,       // lambda falls with size: large grains round
  Custom,  // lambda from a table of (normalised size u in [0, 1], lambda), linear in between
};

// The case whose rule draws a run's shapes. At S = 0 every grain has the same size, so
// "large grains elongated" and "large grains round" mean nothing: case B draws case A's
// sample, grain for grain (protocol/sample.hpp), and its runs are case A's runs
// (study/study_runs.hpp), computed once for both cases.
inline ShapeCase drawn_shape_case(ShapeCase c, double size_span) {
  return size_span == 0.0 && c == ShapeCase::B ? ShapeCase::A : c;
}

// "A", "B" or "CUSTOM": the names the study files use.
inline const char* to_string(ShapeCase c) {
  switch (c) {
    case ShapeCase::A:
      return "A";
    case ShapeCase::B:
      return "B";
    case ShapeCase::Custom:
      return "CUSTOM";
  }
  return "?";
}

// The largest size span S a run may have: at S = 0.95 the largest grain is 39 times the
// smallest. Every check of S (study validation, the sample, the demo command) uses this value.
inline constexpr double kMaxSizeSpan = 0.95;
// The largest elongation lambda of a grain (lambda_min, lambda_max, a custom table's points).
inline constexpr double kMaxLambda = 10.0;
// The most grains a run may have.
inline constexpr int kMaxParticles = 200000;

struct RunParams {
  // Sample
  ShapeCase shape_case = ShapeCase::A;
  double size_span = 0.0;  // S = (dmax - dmin) / (dmax + dmin), in [0, 0.95]
  double lambda_min = 1.0;
  double lambda_max = 5.0;
  std::vector<std::pair<double, double>> custom_lambda;  // (u, lambda), u ascending in [0, 1]
  // The grading: (u, passing), the share of the grains' area below normalised size u, linear in
  // between, from (0, 0) to (1, 1). Empty: uniform by area (protocol/sample.hpp).
  std::vector<std::pair<double, double>> psd;
  int particles = 1000;
  std::uint64_t seed = 1;

  // Materials and loading
  double friction = 0.4;       // grain-grain
  double wall_friction = 0.4;  // grain-wall
  double inertial_number = 1e-3;
  double pressure = 1.0;
  double target_strain = 4.0;  // 400 %

  // Solver
  double time_step = 2e-3;
  double tolerance = 1.666e-4;
  int max_iterations = 10000;
  double theta = 0.5;
  // "anderson" or "nlgs" in study files. Anderson by default: the same convergence check in
  // 10-16 times fewer sweeps on dense packings (docs/performance.md, "Contact solve").
  ContactSolver solver_method = ContactSolver::Anderson;

  // Output
  double output_every_strain = 0.01;     // a time-series row every this much shear strain
  double checkpoint_every_strain = 0.1;  // a checkpoint every this much shear strain
};

}  // namespace granular
