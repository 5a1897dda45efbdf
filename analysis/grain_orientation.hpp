// Orientation of the elongated grains (lambda > 1) (docs/analysis.md, "Grain orientation").
//
// u = (cos phi, sin phi) is a grain's long axis (Frame::angle), an axis: phi and phi + pi are
// the same. Over the elongated grains (each counted once, whatever its size):
//   T = <u (x) u>, whose major direction phi_u in [0, pi) is the mean orientation with respect
//   to the horizontal, and order S = 2 T_1 - 1 = |<e^{2 i phi}>| (the same number in 2D:
//   0 for random axes, 1 when all are parallel);
//   mean inclination <|phi'|>, phi' the axis folded into [-pi/2, pi/2) (0: horizontal), the
//   mean acute angle with the horizontal;
//   P(phi) on the bins of [0, pi), a density (sum_k P_k pi / bins = 1).
#pragma once

#include <vector>

#include "analysis/frame.hpp"

namespace granular {

struct OrientationSums {
  double n = 0.0, c = 0.0, s = 0.0, abs_inclination = 0.0;
  std::vector<double> count;  // per bin
};

struct GrainOrientation {
  int grains = 0;                          // elongated grains
  double txx = 0.0, txy = 0.0, tyy = 0.0;  // T
  double mean_angle = 0.0;                 // phi_u, radians in [0, pi)
  double order = 0.0;                      // S
  double mean_inclination = 0.0;           // <|phi'|>, radians in [0, pi/2]
  std::vector<double> distribution;        // P(phi)
};

// Adds the elongated grains of `frame` whose class (by `lambda_low <= lambda < lambda_high`)
// is selected; pass 1 and +inf for all. `sums.count` must have the bin count.
void add_orientations(const Frame& frame, double lambda_low, double lambda_high,
                      OrientationSums& sums);
GrainOrientation orientation_from(const OrientationSums& sums);

}  // namespace granular
