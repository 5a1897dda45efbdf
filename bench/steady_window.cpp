#include "bench/steady_window.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace granular::bench {

WindowStat window_stat_of(const std::vector<double>& values, int blocks) {
  const int n = static_cast<int>(values.size());
  if (blocks < 2)
    throw std::invalid_argument("window_stat: blocks " + std::to_string(blocks) + " must be >= 2");
  if (n < 2 * blocks)
    throw std::invalid_argument("window_stat: " + std::to_string(n) +
                                " rows in the window, need at least " + std::to_string(2 * blocks) +
                                " (a longer run or window)");
  WindowStat s;
  s.rows = n;
  for (double v : values)
    s.mean += v;
  s.mean /= n;
  double var = 0.0;
  for (double v : values)
    var += (v - s.mean) * (v - s.mean);
  s.std = std::sqrt(var / (n - 1));
  // Block means over equal shares of the rows (the last block takes the remainder).
  std::vector<double> means(static_cast<std::size_t>(blocks), 0.0);
  for (int b = 0; b < blocks; ++b) {
    const int lo = n * b / blocks, hi = n * (b + 1) / blocks;
    for (int i = lo; i < hi; ++i)
      means[std::size_t(b)] += values[std::size_t(i)];
    means[std::size_t(b)] /= (hi - lo);
  }
  double mm = 0.0;
  for (double m : means)
    mm += m;
  mm /= blocks;
  double bvar = 0.0;
  for (double m : means)
    bvar += (m - mm) * (m - mm);
  s.standard_error = std::sqrt(bvar / (blocks - 1) / blocks);
  return s;
}

}  // namespace granular::bench
