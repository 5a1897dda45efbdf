#include "solver/frame.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "solver/world.hpp"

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

Frame capture_frame(const World& world, const std::vector<ContactRecord>& records,
                    std::int64_t step, double strain) {
  const ContactorTable& c = world.contactors();
  const BodyTable& bodies = world.bodies();
  Frame f;
  f.step = step;
  f.time = world.time();
  f.strain = strain;
  f.period_origin = world.settings().period_origin;
  f.period_length = world.period_length();

  // Contactor id -> grain index or wall code; the wall of each body that carries one.
  std::vector<std::int32_t> index(c.size(), 0);
  std::vector<std::int8_t> wall_of_body(bodies.size(), 0);
  int bottoms = 0, tops = 0;
  std::int32_t grains = 0;
  for (ContactorId k = 0; k < c.size(); ++k) {
    if (c.kind[k] != ShapeKind::Wall) {
      index[k] = grains++;
      continue;
    }
    const bool bottom = c.wall_side[k] > 0;
    index[k] = bottom ? kBottomWall : kTopWall;
    wall_of_body[c.body[k]] = bottom ? -1 : 1;
    (bottom ? f.bottom_level : f.top_level) = c.centre[k].y();
    ++(bottom ? bottoms : tops);
  }
  if (bottoms != 1 || tops != 1)
    throw std::invalid_argument("capture_frame: the world has " + std::to_string(bottoms) +
                                " bottom and " + std::to_string(tops) +
                                " top walls; a frame needs exactly one of each");

  f.position.reserve(grains);
  for (ContactorId k = 0; k < c.size(); ++k) {
    if (c.kind[k] == ShapeKind::Wall) continue;
    const BodyId b = c.body[k];
    f.position.push_back(c.centre[k]);
    f.angle.push_back(bodies.angle[b] + c.angle_offset[k]);
    f.diameter.push_back(2.0 * c.radius[k]);
    f.lambda.push_back(1.0 + c.half_length[k] / c.radius[k]);
    const double w = bodies.angular_velocity[b];
    f.velocity.push_back(bodies.velocity[b] + w * perp(c.lever[k]));
    f.angular_velocity.push_back(w);
    f.glued.push_back(wall_of_body[b]);
  }

  f.contacts.reserve(records.size());
  for (const ContactRecord& r : records) {
    FrameContact fc;
    fc.a = index[r.a];
    fc.b = index[r.b];
    fc.feature = r.feature;
    fc.point = r.point;
    fc.normal = r.normal;
    fc.gap = r.gap;
    fc.fn = r.fn;
    fc.ft = r.ft;
    fc.branch = c.kind[r.b] == ShapeKind::Wall ? Vec2(r.point - c.centre[r.a]) : r.branch;
    if (fc.a < 0)
      throw std::invalid_argument("capture_frame: a contact record with a wall on side a");
    f.contacts.push_back(fc);
  }
  return f;
}

}  // namespace granular
