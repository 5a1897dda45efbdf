// The study's test protocol for one run (docs/protocol.md; the paper's section 2):
//
//  1. Sample: sizes uniform by area between dmin and dmax, elongation from the case
//     (sample.hpp), deposited geometrically without overlap in a box periodic in x above a
//     bottom wall (deposition.hpp); a top wall just above the deposit.
//  2. Isotropic compression at pressure P. Vertically, the top wall is free in y under the
//     force P L. Horizontally, the period length L is a degree of freedom of its own, with the
//     top wall's mass M, driven by the horizontal stress: M d(dL/dt)/dt = (sigma_xx - P) h,
//     integrated explicitly once per step (a barostat); its change reaches the grains through
//     their contacts across the periodic boundary (World::set_period_rate), so no grain is
//     moved by hand. Compression ends when, over a window of 2 time units,
//     the solid fraction varies by less than 0.1 % of its mean and the mean p is within 1 % of
//     P (or after a step budget, reported as not reached).
//  3. Simple shear: the grains touching each wall are glued to it; the bottom wall is fixed;
//     the top wall moves at v = gamma_dot h0 in x, with gamma_dot = I sqrt(P / rho) / <d>
//     from the inertial number, and stays free in y under P L; the period is frozen. The run
//     ends at the target strain gamma = v t / h0.
//
// Units: mean size 1 (the midpoint of dmin and dmax), density 1, pressure from the run.
#pragma once

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

#include "engine/world.hpp"
#include "protocol/run_health.hpp"
#include "protocol/run_params.hpp"
#include "protocol/run_results.hpp"

namespace granular {

// What a caller sees while the sample is compressed (called every few steps).
struct CompressionObserver {
  std::function<void(std::int64_t step, double solid_fraction, double p)> on_progress;
  // After every step, with that step's contacts (forces over the step): for time integrals
  // that samples every 20 steps cannot give, such as a wall's impulse.
  std::function<void(std::int64_t step, const std::vector<ContactRecord>& records)> on_step;
  // Return true to give up; compress() then returns with `stopped` set.
  std::function<bool()> should_stop;
};

// Failed: run health (protocol/run_health.hpp) ended the shear; health().failure() says why.
enum class ShearPhase : unsigned char { Built, Compressed, Shearing, Done, Failed };

// What a caller sees while the protocol runs.
struct ShearObserver {
  // A new time-series row (shear phase).
  std::function<void(const SeriesRow&)> on_row;
  // Every `checkpoint_every_strain`: the caller saves with save_checkpoint.
  std::function<void()> on_checkpoint;
  // Asked between steps: return true to stop early (the run can resume from a checkpoint).
  std::function<bool()> should_stop;
};

class SimpleShear {
 public:
  // Draws, deposits and boxes the sample. Throws std::invalid_argument naming a bad value.
  explicit SimpleShear(const RunParams& params);

  // Phase 2. `max_steps` bounds it (0: a budget from the sample size). Compression is not
  // checkpointed: a run stopped here starts again from a new sample.
  CompressionReport compress(std::int64_t max_steps = 0, const CompressionObserver& observer = {});

  // Phase 3, from where it stands (after compress, or resumed from a checkpoint) to the target
  // strain. Returns true when the target strain was reached, false when stopped early or ended
  // by run health (phase() is then Failed).
  bool shear(const ShearObserver& observer);

  SteadyState steady_state() const;

  // Threads of the NLGS sweep (World::set_threads). An execution choice, not a parameter of the
  // run: a checkpoint does not carry it, so set it again after load_checkpoint.
  void set_threads(int threads) { world_.set_threads(threads); }

  // Changes the solver settings (time step, tolerance, sweep cap) of a run compressed but not
  // yet sheared, so that several settings can shear the same compressed sample (the
  // time-versus-error harness, bench/accuracy_sweep.cpp). The shear schedule follows the new
  // time step. Throws std::logic_error once the shear has begun, std::invalid_argument for a
  // bad value.
  void retune_solver(double time_step, double tolerance, int max_iterations, ContactSolver method);

  const RunParams& params() const { return params_; }
  const World& world() const { return world_; }
  ShearPhase phase() const { return phase_; }
  double strain() const;
  double shear_rate() const { return shear_rate_; }
  double wall_velocity() const { return wall_velocity_; }
  double initial_height() const { return h0_; }
  double mean_size() const { return mean_size_; }
  const CompressionReport& compression() const { return compression_; }
  const std::vector<SeriesRow>& series() const { return series_; }
  // Grains touching a wall at the end of the compression that were left free (start of the
  // shear) because the glued layers would have reached each other.
  int unglued() const { return unglued_; }
  // The length of the longest grain, lambda d.
  double longest_grain() const;
  // The least period the compression allows: twice the widest box a grain can have in the
  // broad phase (its length plus the detection margin), with 5 % to spare.
  double period_floor() const;
  // Compression steps in which the barostat was kept from shrinking the period below it.
  std::int64_t period_floor_steps() const { return period_floor_steps_; }
  // The checks of the flow on the compression and every row (protocol/run_health.hpp).
  const RunHealth& health() const { return health_; }
  std::int64_t shear_steps_total() const;

  // The measurements of one row at the current state. The stress tensor and the wall forces
  // of a rigid packing jump from step to step, so a row's values of those are means over the
  // steps since the previous row (sampled every step); the rest is the current state.
  SeriesRow measure() const;

  // Everything needed to continue bit for bit, the world included.
  void save_checkpoint(std::ostream& out) const;
  // Throws std::runtime_error if the checkpoint is unreadable or was made for other params.
  static SimpleShear load_checkpoint(std::istream& in, const RunParams& params);
  // Reads only a checkpoint's header (format, version, the run parameters it was made for) and
  // throws std::runtime_error as load_checkpoint would for it: a cheap check of a file before
  // it is kept (the server checks uploaded checkpoints so).
  static void check_checkpoint_header(std::istream& in, const RunParams& params);

 private:
  struct Resume {};
  SimpleShear(Resume, const RunParams& params, World world);
  void start_shear();
  // Adds this step's stress and wall force to the running means of the current row.
  void accumulate();
  struct Sums {
    double xx = 0.0, yy = 0.0, xy = 0.0, yx = 0.0, wall_x = 0.0, wall_y = 0.0;
    double unbalanced_mean = 0.0, unbalanced_max = 0.0;
    int samples = 0, capped = 0;
  };
  Sums sums_;
  double wall_level(ContactorId wall) const;
  double height() const;

  RunParams params_;
  World world_;
  BodyId bottom_ = 0, top_ = 0;
  ContactorId bottom_wall_ = 0, top_wall_ = 0;
  double grain_area_ = 0.0;
  double mean_size_ = 1.0;  // number mean <d>, for the inertial number
  double shear_rate_ = 0.0;
  double wall_velocity_ = 0.0;
  double h0_ = 0.0;
  std::int64_t shear_step_ = 0;  // steps taken in the shear phase
  int unglued_ = 0;  // grains touching a wall left free so that the glued layers cannot meet
  std::int64_t period_floor_steps_ = 0;  // compression steps with the period held at its floor
  RunHealth health_;
  // A fresh RunHealth for the shear, with the compression's checks (start and resume).
  void start_health();
  ShearPhase phase_ = ShearPhase::Built;
  CompressionReport compression_;
  std::vector<SeriesRow> series_;
  std::vector<ContactRecord> records_;  // scratch, reused every step
};

}  // namespace granular
