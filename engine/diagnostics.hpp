// What one time step reports, and what the engine accumulates over a run.
#pragma once

#include <cstdint>

namespace granular {

struct StepReport {
  std::int64_t step = 0;  // index of the step just taken (1 for the first)
  double time = 0.0;      // time at the end of the step

  // NLGS
  int iterations = 0;
  bool converged = false;  // false when the sweep cap was hit before the criterion was met
  double residual = 0.0;   // max(|MeanDVoR|, QuadDV, QuadDVR) * tolerance (nlgs.hpp)
  double quad_dv = 0.0, quad_dvr = 0.0, mean_dvor = 0.0;

  // Contacts: every detected point (gap below alert), and those carrying a force.
  int contacts = 0;
  int active_contacts = 0;
  bool neighbour_rebuild = false;  // the candidate list was rebuilt at this step

  // Overlap max(0, -gap) of the contact points found at this step's detection, relative to the
  // smallest grain size dmin: the maximum, and the mean over the points that overlap.
  double max_penetration = 0.0;
  double mean_penetration = 0.0;

  // Kinetic energy at the end of the step of the bodies that carry no wall.
  double kinetic_energy = 0.0;

  // Wall-clock seconds spent in detection (poses, candidate pairs, narrow phase, warm start),
  // in the contact solve (Delassus blocks and NLGS), and in the whole step.
  double seconds_detection = 0.0;
  double seconds_solve = 0.0;
  double seconds_total = 0.0;

  // The unbalanced force of the grains (free bodies that carry no wall), m |dv| / dt over the
  // step, relative to the mean normal force of the contacts that carry one: the mean over the
  // grains and the largest. Zero in static equilibrium; in a flow, the grains' accelerations,
  // to which a solve stopped short of its fixed point adds. 0 when no contact carries a force.
  // Last, so that snapshots before them hold the fields above (engine/world_snapshot.cpp).
  double unbalanced_mean = 0.0;
  double unbalanced_max = 0.0;
};

struct RunStats {
  std::int64_t steps = 0;
  std::int64_t steps_not_converged = 0;
  std::int64_t total_iterations = 0;
  std::int64_t neighbour_rebuilds = 0;
  double seconds_detection = 0.0;
  double seconds_solve = 0.0;
  double seconds_total = 0.0;
};

}  // namespace granular
