#include "engine/box_scene.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

namespace granular {

namespace {

struct GrainSpec {
  double d, lambda, angle;
};

}  // namespace

BoxScene build_box_scene(const BoxSceneOptions& o, Settings settings) {
  if (o.grains < 1) throw std::invalid_argument("box scene: grains must be >= 1");
  if (!(o.size_span >= 0.0 && o.size_span < 1.0))
    throw std::invalid_argument("box scene: size_span must be in [0, 1)");
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const double dmin = 1.0 - o.size_span, dmax = 1.0 + o.size_span;
  auto lambda_of = [&](double d) {
    if (dmax == dmin) return o.lambda_min;
    const double u = (d - dmin) / (dmax - dmin);
    return o.lambda_min + (o.elongation_falls ? 1.0 - u : u) * (o.lambda_max - o.lambda_min);
  };
  // Uniform by area: the number density of sizes is proportional to 1 / area(d). Rejection
  // against the largest value of 1 / area on the size range.
  double inv_area_max = 0.0;
  for (int i = 0; i <= 64; ++i) {
    const double d = dmin + (dmax - dmin) * i / 64.0;
    inv_area_max = std::max(inv_area_max, 1.0 / rcr_area(d, lambda_of(d)));
  }
  std::vector<GrainSpec> specs;
  double area = 0.0;
  while (static_cast<int>(specs.size()) < o.grains) {
    const double d = dmin + (dmax - dmin) * uni(rng);
    const double lambda = lambda_of(d);
    if (uni(rng) * inv_area_max > 1.0 / rcr_area(d, lambda)) continue;
    // Nearly flat, pointing either way.
    const double tilt = 0.1 * (uni(rng) - 0.5) + (uni(rng) < 0.5 ? 0.0 : std::numbers::pi);
    specs.push_back({d, lambda, tilt});
    area += rcr_area(d, lambda);
  }

  // Period from the expected packed height (solid fraction about 0.8).
  const double packed_height = std::sqrt(area / 0.8 / o.aspect);
  // At least 2.5 longest grains; growing, the longest is the largest grain, falling it is the
  // longest of d lambda(d) over the sizes.
  double longest = dmax * o.lambda_max;
  if (o.elongation_falls) {
    longest = 0.0;
    for (int i = 0; i <= 64; ++i) {
      const double d = dmin + (dmax - dmin) * i / 64.0;
      longest = std::max(longest, d * lambda_of(d));
    }
  }
  const double period = std::max(o.aspect * packed_height, 2.5 * (longest + 0.5));
  settings.period_origin = 0.0;
  settings.period_length = period;
  settings.friction = FrictionTable(o.friction);
  BoxScene scene{World(settings), 0, 0, period, area};
  World& w = scene.world;

  // Rows of grains of similar height, so the layout is already fairly dense and compression
  // is short and gentle; the rows are then stacked in random order so sizes are mixed at the
  // scale of a few rows. Grains lie nearly flat (random tilt below 0.05 rad, either way round).
  std::sort(specs.begin(), specs.end(),
            [](const GrainSpec& a, const GrainSpec& b) { return a.d > b.d; });
  const double gap = 0.02;
  struct Row {
    std::size_t first, last;
    double height;
  };
  std::vector<Row> rows;
  {
    double x = 0.0;
    for (std::size_t i = 0; i < specs.size(); ++i) {
      const GrainSpec& g = specs[i];
      const double h = 0.5 * (g.lambda - 1.0) * g.d, r = 0.5 * g.d;
      const double bx = std::abs(std::cos(g.angle)) * h + r,
                   by = std::abs(std::sin(g.angle)) * h + r;
      if (rows.empty() || x + 2.0 * bx + gap > period) {
        rows.push_back({i, i, 0.0});
        x = 0.0;
      }
      rows.back().last = i + 1;
      rows.back().height = std::max(rows.back().height, 2.0 * by);
      x += 2.0 * bx + gap;
    }
  }
  std::shuffle(rows.begin(), rows.end(), rng);

  const double wall_mass = o.wall_mass_ratio * area;
  scene.bottom = w.add_wall(0.0, +1, wall_mass);
  double y = gap;
  for (const Row& row : rows) {
    double x = 0.0;
    for (std::size_t i = row.first; i < row.last; ++i) {
      const GrainSpec& g = specs[i];
      const double h = 0.5 * (g.lambda - 1.0) * g.d, r = 0.5 * g.d;
      const double bx = std::abs(std::cos(g.angle)) * h + r;
      w.add_grain(Vec2(x + bx + 0.5 * gap, y + 0.5 * row.height), g.angle, g.d, g.lambda);
      x += 2.0 * bx + gap;
    }
    y += row.height + gap;
  }
  const double top_level = y;
  scene.top = w.add_wall(top_level, -1, wall_mass);
  w.set_dof(scene.top, kY, DofMode::Free);
  w.set_force(scene.top, kY, -o.pressure * period);
  return scene;
}

double solid_fraction(const BoxScene& s) {
  const double h = s.world.bodies().position[s.top].y() - s.world.bodies().position[s.bottom].y();
  return s.grain_area / (h * s.period);
}

}  // namespace granular
