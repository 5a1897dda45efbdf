#include "geometry/shape.hpp"

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>

namespace granular {

const char* to_string(ShapeKind kind) {
  switch (kind) {
    case ShapeKind::Disk:
      return "disk";
    case ShapeKind::Rcr:
      return "rcr";
    case ShapeKind::Wall:
      return "wall";
  }
  return "unknown";
}

double rcr_area(double d, double lambda) {
  return std::numbers::pi * d * d / 4.0 + (lambda - 1.0) * d * d;
}

double rcr_polar_moment(double d, double lambda) {
  const double pi = std::numbers::pi;
  const double r = 0.5 * d;
  const double a = (lambda - 1.0) * d;
  const double rectangle = a * d * (a * a + d * d) / 12.0;
  const double caps =
      pi * r * r * r * r / 2.0 + pi * r * r * a * a / 4.0 + 4.0 * a * r * r * r / 3.0;
  return rectangle + caps;
}

MassProperties rcr_mass_properties(double d, double lambda, double density) {
  auto refuse = [](const char* what, double value) {
    std::ostringstream msg;
    msg.precision(17);
    msg << what << " (got " << value << ")";
    throw std::invalid_argument(msg.str());
  };
  if (!(d > 0.0) || !std::isfinite(d)) refuse("particle size d must be finite and > 0", d);
  if (!(lambda >= 1.0) || !std::isfinite(lambda))
    refuse("particle elongation lambda must be finite and >= 1", lambda);
  if (!(density > 0.0) || !std::isfinite(density))
    refuse("particle density must be finite and > 0", density);
  const double area = rcr_area(d, lambda);
  return {area, area * density, rcr_polar_moment(d, lambda) * density};
}

}  // namespace granular
