// What one run of the protocol produces, as plain values: its time-series rows, the report of
// its compression and its steady state. The archive, the worker's reports and the harness read
// these without the engine.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace granular {

struct SeriesRow {
  std::int64_t step = 0;
  double strain = 0.0, time = 0.0;
  double solid_fraction = 0.0;
  double sxx = 0.0, syy = 0.0, sxy = 0.0;
  double p = 0.0, q = 0.0, q_over_p = 0.0;
  double coordination = 0.0, floating_fraction = 0.0;
  double wall_normal = 0.0, wall_shear = 0.0;  // force of the sample on the top wall, per length
  int nlgs_iterations = 0;
  double nlgs_residual = 0.0;
  double max_penetration = 0.0;  // relative to dmin
  double kinetic_energy = 0.0;
  // The run's own check of its solve, no reference needed (docs/accuracy.md, "Solver error").
  // The contact stress against the wall loads, (sigma_yy - wall_normal) / P and
  // (sigma_xy - wall_shear) / P, with sigma_xy the sum of f_x l_y (the wall plane's traction;
  // sxy above is the symmetric part): zero in a quasi-static flow; the sample's inertia, and a
  // solve short of its fixed point, set them off.
  double balance_yy = 0.0, balance_xy = 0.0;
  // The grains' unbalanced force relative to the mean contact force (engine/diagnostics.hpp):
  // the mean over the grains and the largest, each a mean over the row's steps.
  double unbalanced_mean = 0.0, unbalanced_max = 0.0;
  double capped_fraction = 0.0;  // of the row's steps, those that hit the sweep cap
};

// Column names of SeriesRow in CSV order, and one row as CSV.
const std::vector<std::string>& series_columns();
std::string series_csv_line(const SeriesRow& row);

struct MeanStd {
  double mean = 0.0, std = 0.0;
};

struct SteadyState {
  double from_strain = 0.0;  // the window: the last 20 % of the target strain
  int rows = 0;
  MeanStd solid_fraction, q_over_p, p, coordination, floating_fraction;
  // The solve's own checks over the window (SeriesRow), and the fraction of its steps that hit
  // the sweep cap.
  MeanStd balance_yy, balance_xy, unbalanced_mean, unbalanced_max;
  double capped_fraction = 0.0;
};

struct CompressionReport {
  std::int64_t steps = 0;
  bool reached = false;  // the solid-fraction and pressure criteria were met
  double solid_fraction = 0.0;
  double p = 0.0;             // mean over the criterion's window
  double sxx_over_syy = 0.0;  // ratio of the window means
  double period = 0.0;
  double height = 0.0;
  bool stopped = false;  // asked to stop before the end: the sample is unusable
};

// The steady state of a shear to `target_strain`: mean and standard deviation of each value
// over the rows in the last 20 % of the target strain.
SteadyState steady_state_of(const std::vector<SeriesRow>& series, double target_strain);

}  // namespace granular
