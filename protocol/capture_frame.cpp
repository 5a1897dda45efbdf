#include "protocol/capture_frame.hpp"

#include <stdexcept>
#include <string>

#include "protocol/simple_shear.hpp"

namespace granular {

Frame capture_frame(const SimpleShear& run) {
  std::vector<ContactRecord> records;
  run.world().contact_records(records);
  return capture_frame(run.world(), records, run.world().stats().steps, run.strain());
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
