#include "analysis/grain_orientation.hpp"

#include <cmath>
#include <numbers>

#include "analysis/fabric.hpp"

namespace granular {

void add_orientations(const Frame& frame, double lambda_low, double lambda_high,
                      OrientationSums& sums) {
  constexpr double pi = std::numbers::pi;
  const int bins = static_cast<int>(sums.count.size());
  for (std::size_t i = 0; i < frame.grains(); ++i) {
    const double lambda = frame.lambda[i];
    // A disk has no axis; lambda is exactly 1 for disks (Frame::lambda).
    if (!(lambda > 1.0) || lambda < lambda_low || !(lambda < lambda_high)) continue;
    double phi = std::fmod(frame.angle[i], pi);  // the axis in [0, pi)
    if (phi < 0.0) phi += pi;
    if (phi >= pi) phi = 0.0;
    sums.n += 1.0;
    sums.c += std::cos(2.0 * phi);
    sums.s += std::sin(2.0 * phi);
    sums.abs_inclination += phi < 0.5 * pi ? phi : pi - phi;
    if (bins > 0) {
      int k = static_cast<int>(phi / (pi / bins));
      k = k >= bins ? bins - 1 : k;
      sums.count[k] += 1.0;
    }
  }
}

GrainOrientation orientation_from(const OrientationSums& sums) {
  constexpr double pi = std::numbers::pi;
  GrainOrientation o;
  o.grains = static_cast<int>(sums.n);
  const std::size_t bins = sums.count.size();
  o.distribution.assign(bins, 0.0);
  if (sums.n == 0.0) return o;
  const double c = sums.c / sums.n, s = sums.s / sums.n;
  // <u u>: cos^2 = (1 + cos 2 phi)/2, sin^2 = (1 - cos 2 phi)/2, cos sin = sin 2 phi / 2.
  o.txx = 0.5 * (1.0 + c);
  o.tyy = 0.5 * (1.0 - c);
  o.txy = 0.5 * s;
  o.order = std::hypot(c, s);
  o.mean_angle = axial_angle(c, s);
  o.mean_inclination = sums.abs_inclination / sums.n;
  for (std::size_t k = 0; k < bins; ++k)
    o.distribution[k] = sums.count[k] / (sums.n * (pi / double(bins)));
  return o;
}

}  // namespace granular
