#include "vtk_export/frame_vtk.hpp"

#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "geometry/period.hpp"

namespace granular::vtk {

namespace {

constexpr double kPi = std::numbers::pi;

Vec2 centre_of(const Frame& f, std::size_t i) {
  return {f.period().wrap(f.position[i].x()), f.position[i].y()};
}

void push3(DataArray& a, const Vec2& v) {
  a.reals.push_back(v.x());
  a.reals.push_back(v.y());
  a.reals.push_back(0.0);  // VTK's vectors have three components
}

// The per-grain arrays, the same for the outlines (cell data) and the centres (point data).
std::vector<DataArray> grain_arrays(const Frame& f, const ContactNetwork& net,
                                    const FrameVtkOptions& o) {
  const std::size_t n = f.grains();
  if (net.floating.size() != n || net.active.size() != n || net.z.size() != n)
    throw std::invalid_argument("the contact network has " + std::to_string(net.floating.size()) +
                                " grains, the frame " + std::to_string(n));
  DataArray grain = integer_array("grain", ScalarType::Int32);
  DataArray diameter = real_array("diameter"), lambda = real_array("lambda");
  DataArray angle = real_array("angle"), velocity = real_array("velocity", 3);
  DataArray omega = real_array("angular_velocity");
  DataArray shape_class = integer_array("shape_class", ScalarType::Int32);
  DataArray floating = integer_array("floating", ScalarType::UInt8);
  DataArray glued = integer_array("glued", ScalarType::Int8);
  DataArray active = integer_array("active_contacts", ScalarType::Int32);
  DataArray z = integer_array("z", ScalarType::Int32);
  for (std::size_t i = 0; i < n; ++i) {
    grain.integers.push_back(static_cast<std::int64_t>(i));
    diameter.reals.push_back(f.diameter[i]);
    lambda.reals.push_back(f.lambda[i]);
    angle.reals.push_back(f.angle[i]);
    push3(velocity, f.velocity[i]);
    omega.reals.push_back(f.angular_velocity[i]);
    shape_class.integers.push_back(o.classes.of(f.lambda[i]));
    floating.integers.push_back(net.floating[i]);
    glued.integers.push_back(f.glued[i]);
    active.integers.push_back(net.active[i]);
    z.integers.push_back(net.z[i]);
  }
  return {grain, diameter, lambda, angle, velocity, omega, shape_class, floating, glued, active, z};
}

}  // namespace

void FrameVtkOptions::validate() const {
  if (arc_segments < kMinArcSegments || arc_segments > kMaxArcSegments)
    throw std::invalid_argument("arc segments " + std::to_string(arc_segments) +
                                " is not between " + std::to_string(kMinArcSegments) + " and " +
                                std::to_string(kMaxArcSegments));
  if (!(classes.width > 0.0) || !std::isfinite(classes.width) || classes.count < 1)
    throw std::invalid_argument("shape classes of width " + std::to_string(classes.width) +
                                " and count " + std::to_string(classes.count) + " are not classes");
  network.validate();
}

std::vector<Vec2> grain_outline(const Frame& f, std::size_t i, int arc_segments) {
  const Vec2 c = centre_of(f, i);
  const double r = f.radius(i), h = f.half_length(i);
  std::vector<Vec2> out;
  if (h <= 0.0) {  // a disk (lambda = 1)
    const int m = 2 * arc_segments;
    for (int k = 0; k < m; ++k) {
      const double t = 2.0 * kPi * k / m;
      out.emplace_back(c.x() + r * std::cos(t), c.y() + r * std::sin(t));
    }
    return out;
  }
  // Two half-disks of radius r around the core's ends c +- h u, each from one flat side to the
  // other; the flat sides are the segments that join them.
  const double a = f.angle[i];
  const Vec2 u(std::cos(a), std::sin(a));
  for (int end = 0; end < 2; ++end) {
    const Vec2 cap = end == 0 ? Vec2(c + h * u) : Vec2(c - h * u);
    const double start = a - 0.5 * kPi + kPi * end;
    for (int k = 0; k <= arc_segments; ++k) {
      const double t = start + kPi * k / arc_segments;
      out.emplace_back(cap.x() + r * std::cos(t), cap.y() + r * std::sin(t));
    }
  }
  return out;
}

std::vector<DataArray> frame_field_data(const Frame& f) {
  DataArray step = integer_array("step", ScalarType::Int64);
  step.integers = {f.step};
  std::vector<DataArray> out = {step};
  const std::pair<const char*, double> reals[] = {{"time", f.time},
                                                  {"strain", f.strain},
                                                  {"period_origin", f.period_origin},
                                                  {"period_length", f.period_length},
                                                  {"bottom_level", f.bottom_level},
                                                  {"top_level", f.top_level}};
  for (const auto& [name, v] : reals) {
    DataArray a = real_array(name);
    a.reals = {v};
    out.push_back(a);
  }
  return out;
}

PolyData grain_polygons(const Frame& f, const ContactNetwork& net, const FrameVtkOptions& o) {
  f.validate();
  o.validate();
  PolyData d;
  d.point_type = ScalarType::Float32;
  for (std::size_t i = 0; i < f.grains(); ++i) {
    const std::vector<Vec2> outline = grain_outline(f, i, o.arc_segments);
    const std::int64_t first = static_cast<std::int64_t>(d.point_count());
    for (const Vec2& p : outline)
      d.add_point(p.x(), p.y());
    d.polys.add_run(first, static_cast<std::int64_t>(outline.size()));
  }
  d.cell_data = grain_arrays(f, net, o);
  d.field_data = frame_field_data(f);
  return d;
}

PolyData grain_centres(const Frame& f, const ContactNetwork& net, const FrameVtkOptions& o) {
  f.validate();
  o.validate();
  PolyData d;
  DataArray axis = real_array("axis", 3), length = real_array("length");
  for (std::size_t i = 0; i < f.grains(); ++i) {
    const Vec2 c = centre_of(f, i);
    d.verts.add_run(d.add_point(c.x(), c.y()), 1);
    push3(axis, Vec2(std::cos(f.angle[i]), std::sin(f.angle[i])));
    length.reals.push_back(f.lambda[i] * f.diameter[i]);
  }
  d.point_data = grain_arrays(f, net, o);
  d.point_data.push_back(axis);
  d.point_data.push_back(length);
  d.field_data = frame_field_data(f);
  return d;
}

PolyData contact_lines(const Frame& f, const ContactNetwork& net, const FrameVtkOptions& o) {
  f.validate();
  o.validate();
  // Per point, the activity of its pair: the points of a two-point contact share the pair's
  // summed normal force, which can be above the threshold while one point's is not.
  std::vector<std::uint8_t> pair_active(f.contacts.size(), 0);
  for (const ContactPair& p : net.pairs) {
    if (p.first < 0 || p.points < 1 ||
        static_cast<std::size_t>(p.first) + static_cast<std::size_t>(p.points) > f.contacts.size())
      throw std::invalid_argument("the contact network names contact points " +
                                  std::to_string(p.first) + " to " +
                                  std::to_string(p.first + p.points - 1) + ", the frame has " +
                                  std::to_string(f.contacts.size()));
    for (std::int32_t k = 0; k < p.points; ++k)
      pair_active[static_cast<std::size_t>(p.first + k)] = p.active ? 1 : 0;
  }
  const Period period = f.period();
  PolyData d;
  DataArray a = integer_array("a", ScalarType::Int32), b = integer_array("b", ScalarType::Int32);
  DataArray feature = integer_array("feature", ScalarType::UInt8);
  DataArray active = integer_array("active", ScalarType::UInt8);
  DataArray fn = real_array("fn"), ft = real_array("ft"), gap = real_array("gap");
  DataArray normal = real_array("normal", 3), force = real_array("force", 3);
  DataArray point = real_array("point", 3), branch = real_array("branch", 3);
  // fn on the lines' points too, so that a Tube filter can vary its radius by it directly
  // (each line has points of its own, so no value is shared between two contacts).
  DataArray point_fn = real_array("fn");
  for (std::size_t k = 0; k < f.contacts.size(); ++k) {
    const FrameContact& c = f.contacts[k];
    const Vec2 from = centre_of(f, static_cast<std::size_t>(c.a));
    const Vec2 to = from + Vec2(period.min_image(c.branch.x()), c.branch.y());
    const std::int64_t first = d.add_point(from.x(), from.y());
    d.add_point(to.x(), to.y());
    d.lines.add_run(first, 2);
    a.integers.push_back(c.a);
    b.integers.push_back(c.b);
    feature.integers.push_back(c.feature);
    active.integers.push_back(pair_active[k]);
    fn.reals.push_back(c.fn);
    ft.reals.push_back(c.ft);
    gap.reals.push_back(c.gap);
    push3(normal, c.normal);
    push3(force, c.force());
    push3(point, c.point);
    push3(branch, c.branch);
    point_fn.reals.push_back(c.fn);
    point_fn.reals.push_back(c.fn);
  }
  d.cell_data = {a, b, feature, active, fn, ft, gap, normal, force, point, branch};
  d.point_data = {point_fn};
  d.field_data = frame_field_data(f);
  return d;
}

PolyData wall_lines(const Frame& f) {
  f.validate();
  PolyData d;
  DataArray wall = integer_array("wall", ScalarType::Int32);
  const double x0 = f.period_origin, x1 = f.period_origin + f.period_length;
  const auto line = [&](Vec2 p, Vec2 q, std::int32_t code) {
    const std::int64_t first = d.add_point(p.x(), p.y());
    d.add_point(q.x(), q.y());
    d.lines.add_run(first, 2);
    wall.integers.push_back(code);
  };
  line({x0, f.bottom_level}, {x1, f.bottom_level}, kBottomWall);
  line({x0, f.top_level}, {x1, f.top_level}, kTopWall);
  // The period's edges, code 0: where the cell repeats.
  if (f.period().active()) {
    line({x0, f.bottom_level}, {x0, f.top_level}, 0);
    line({x1, f.bottom_level}, {x1, f.top_level}, 0);
  }
  d.cell_data = {wall};
  d.field_data = frame_field_data(f);
  return d;
}

}  // namespace granular::vtk
