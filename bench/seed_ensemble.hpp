// Settings against a reference over many independent samples (seeds): the paired difference of
// each setting's steady q/p and solid fraction from the reference's on the same sample, its
// mean and the standard error of that mean. One sample's noise (2 sigma of about 0.04 in q/p at
// 200 grains) hides errors of 0.01; differences paired on the same compressed sample over
// 16-32 seeds do not (docs/accuracy.md, "Certified settings").
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace granular::bench {

// One row of accuracy_sweep's runs.csv: a setting sheared on one compressed sample.
struct SeedRun {
  std::string scene;  // the sample: size, S, I, strain, window and seed (accuracy_sweep.cpp)
  std::string shape_case;
  std::string setting;  // "method, dt D, tol T, cap C"
  bool reference = false;
  double qp = 0.0, nu = 0.0;
  double wall_s = 0.0, sweeps_per_step = 0.0;
  int rows = 0;  // time-series rows in the steady window
};

// A run whose window holds fewer than this share of the most rows any run of its scene holds
// ended before its target strain (run health ends a run whose sample flies apart; its window
// means are then of a part of the window, or of a sample no longer sheared as asked).
inline constexpr double kCompleteWindowShare = 0.95;

// The rows of runs.csv files written by accuracy_sweep. Throws std::runtime_error naming the
// file and the line when a row cannot be read.
std::vector<SeedRun> read_sweep_runs(const std::filesystem::path& file);

struct PairedDifference {
  std::string shape_case, setting;
  int samples = 0;  // samples with both this setting and the reference, both complete
  // Runs of this setting that ended before the window's end, on samples whose reference did
  // not (a setting that loses samples is not certified), and samples left out because their
  // reference ended early.
  int ended_early = 0, reference_ended_early = 0;
  double dqp = 0.0, dqp_se = 0.0;  // mean of (setting - reference) and its standard error
  double dnu = 0.0, dnu_se = 0.0;
  double wall_s = 0.0, reference_wall_s = 0.0;  // mean wall time per run, over those samples
  double sweeps_per_step = 0.0;
  // |mean| + 2 standard errors within the bounds, on at least 2 samples, and no run of the
  // setting ended early: the difference is known to be that small.
  bool certified(double qp_bound, double nu_bound) const;
};

// For each case and setting other than the reference, over the samples (scene, case) that hold
// the reference and the setting, both complete (kCompleteWindowShare); sorted by case, then by
// mean wall time. Throws
// std::invalid_argument when a sample holds two reference runs, or two runs of one setting.
std::vector<PairedDifference> paired_differences(const std::vector<SeedRun>& runs);

}  // namespace granular::bench
