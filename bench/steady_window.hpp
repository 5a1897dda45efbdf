// Steady-state statistics of a time series over a strain window, with the statistical error
// of the mean: the time-versus-error harness (accuracy_sweep.cpp) must not call a difference
// inside the noise an error.
#pragma once

#include <vector>

#include "protocol/simple_shear.hpp"

namespace granular::bench {

struct WindowStat {
  double mean = 0.0;
  double std = 0.0;  // of the rows
  // Standard error of the mean from `blocks` consecutive block means: neighbouring rows of a
  // sheared packing are correlated, so std / sqrt(rows) would understate the error.
  double standard_error = 0.0;
  int rows = 0;
};

// Statistic of `value(row)` over the rows with from <= strain <= to. Throws
// std::invalid_argument when fewer than 2 * blocks rows fall in the window.
template <class F>
WindowStat window_stat(const std::vector<SeriesRow>& series, double from, double to, F&& value,
                       int blocks = 4);

// Non-template core: the values in order.
WindowStat window_stat_of(const std::vector<double>& values, int blocks);

template <class F>
WindowStat window_stat(const std::vector<SeriesRow>& series, double from, double to, F&& value,
                       int blocks) {
  std::vector<double> v;
  for (const SeriesRow& r : series)
    if (r.strain >= from - 1e-12 && r.strain <= to + 1e-12) v.push_back(value(r));
  return window_stat_of(v, blocks);
}

}  // namespace granular::bench
