#include "analysis/shape_classes.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace granular {

ShapeClassBins shape_class_bins(double width, double top, double largest_lambda) {
  if (!(width > 0.0) || !std::isfinite(width))
    throw std::invalid_argument("shape classes: class width " + std::to_string(width) +
                                " must be finite and > 0");
  if (top == 0.0) top = largest_lambda;
  if (!(top >= 1.0) || !std::isfinite(top))
    throw std::invalid_argument("shape classes: top lambda " + std::to_string(top) +
                                " must be finite and >= 1");
  ShapeClassBins b;
  b.width = width;
  // ceil, less a relative round-off so that a top exactly on an edge (5 with width 1) closes
  // the class below it instead of opening an empty one.
  const double span = (top - 1.0) / width;
  b.count = std::max(1, static_cast<int>(std::ceil(span - 1e-9 * std::max(1.0, span))));
  return b;
}

void class_stresses(const Frame& frame, const ShapeClassBins& bins,
                    const std::vector<Tensor2>& moments, const StressState& total,
                    std::vector<ClassStress>& out) {
  out.assign(static_cast<std::size_t>(bins.count), ClassStress{});
  for (std::size_t i = 0; i < frame.grains(); ++i)
    out[bins.of(frame.lambda[i])].sigma += moments[i];
  const double v = frame.volume();
  for (ClassStress& c : out) {
    c.sigma.xx /= v;
    c.sigma.xy /= v;
    c.sigma.yx /= v;
    c.sigma.yy /= v;
    c.p = 0.5 * (c.sigma.xx + c.sigma.yy);
    c.q = deviator_along(c.sigma, total.major_angle);
    c.q_own = std::hypot(0.5 * (c.sigma.xx - c.sigma.yy), 0.5 * (c.sigma.xy + c.sigma.yx));
  }
}

}  // namespace granular
