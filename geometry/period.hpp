// Periodic boundary along x: wrapping of positions and minimum-image differences.
// A period of 0 means "not periodic" and every function is then the identity.
#pragma once

#include <cmath>

namespace granular {

struct Period {
  double origin = 0.0;  // the box spans [origin, origin + length) in x
  double length = 0.0;  // 0: no periodicity

  bool active() const { return length > 0.0; }

  // x brought into [origin, origin + length).
  double wrap(double x) const {
    if (!active()) return x;
    double u = x - origin;
    u -= length * std::floor(u / length);
    if (u >= length) u = 0.0;  // -tiny wraps to length exactly after rounding
    return origin + u;
  }

  // The image of dx closest to 0: the minimum-image x difference, in [-length/2, length/2].
  double min_image(double dx) const {
    if (!active()) return dx;
    return dx - length * std::nearbyint(dx / length);
  }
};

}  // namespace granular
