#include "analysis/frame.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace granular {

namespace {

[[noreturn]] void bad(const std::string& what) {
  throw std::invalid_argument("frame: " + what);
}

bool finite(const Vec2& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y());
}

}  // namespace

void Frame::validate() const {
  const std::size_t n = position.size();
  auto check_size = [&](std::size_t size, const char* name) {
    if (size != n)
      bad(std::string(name) + " has " + std::to_string(size) + " entries for " + std::to_string(n) +
          " grains");
  };
  check_size(angle.size(), "angle");
  check_size(diameter.size(), "diameter");
  check_size(lambda.size(), "lambda");
  check_size(velocity.size(), "velocity");
  check_size(angular_velocity.size(), "angular_velocity");
  check_size(glued.size(), "glued");
  if (!(period_length >= 0.0) || !std::isfinite(period_length))
    bad("period_length " + std::to_string(period_length) + " is not a length");
  if (!std::isfinite(period_origin)) bad("period_origin is not finite");
  if (!(top_level > bottom_level))
    bad("top_level " + std::to_string(top_level) + " is not above bottom_level " +
        std::to_string(bottom_level));
  for (std::size_t i = 0; i < n; ++i) {
    const std::string at = " of grain " + std::to_string(i);
    if (!finite(position[i]) || !std::isfinite(angle[i])) bad("non-finite position" + at);
    if (!(diameter[i] > 0.0) || !std::isfinite(diameter[i]))
      bad("diameter " + std::to_string(diameter[i]) + at + " is not positive");
    if (!(lambda[i] >= 1.0) || !std::isfinite(lambda[i]))
      bad("lambda " + std::to_string(lambda[i]) + at + " is below 1");
    if (!finite(velocity[i]) || !std::isfinite(angular_velocity[i]))
      bad("non-finite velocity" + at);
    if (glued[i] < -1 || glued[i] > 1) bad("glued " + std::to_string(glued[i]) + at);
  }
  for (std::size_t k = 0; k < contacts.size(); ++k) {
    const FrameContact& c = contacts[k];
    const std::string at = " of contact " + std::to_string(k);
    if (c.a < 0 || std::size_t(c.a) >= n) bad("grain a = " + std::to_string(c.a) + at);
    if (!(c.b == kBottomWall || c.b == kTopWall || (c.b >= 0 && std::size_t(c.b) < n)))
      bad("b = " + std::to_string(c.b) + at);
    if (c.b == c.a) bad("a grain in contact with itself" + at);
    if (!finite(c.point) || !finite(c.normal) || !finite(c.branch) || !std::isfinite(c.fn) ||
        !std::isfinite(c.ft) || !std::isfinite(c.gap))
      bad("non-finite value" + at);
  }
}

}  // namespace granular
