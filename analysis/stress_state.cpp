#include "analysis/stress_state.hpp"

#include <cmath>
#include <numbers>

namespace granular {

void stress_invariants(StressState& s) {
  const double sym = 0.5 * (s.xy + s.yx);
  const double centre = 0.5 * (s.xx + s.yy);
  const double radius = std::hypot(0.5 * (s.xx - s.yy), sym);
  s.p = centre;
  s.q = radius;
  double angle = 0.5 * std::atan2(2.0 * sym, s.xx - s.yy);
  if (angle < 0.0) angle += std::numbers::pi;
  s.major_angle = angle;
}

}  // namespace granular
