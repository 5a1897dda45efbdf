#include "bench/dense_packing.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <tuple>

namespace granular::bench {

Settings study_settings() {
  Settings s;
  s.time_step = 2e-3;
  s.tolerance = 1.666e-4;
  s.max_iterations = 10000;
  return s;
}

const BoxScene& dense_sheared_packing(const PackingSpec& spec) {
  using Key = std::tuple<int, double, double, double>;
  static std::map<Key, std::unique_ptr<BoxScene>> cache;
  const Key key{spec.grains, spec.size_span, spec.lambda_max, spec.friction};
  if (auto it = cache.find(key); it != cache.end()) return *it->second;

  const auto t0 = std::chrono::steady_clock::now();
  BoxSceneOptions o;
  o.grains = spec.grains;
  o.size_span = spec.size_span;
  o.lambda_max = spec.lambda_max;
  o.friction = spec.friction;
  // Settling under a weak gravity (every row falls at once, instead of waiting for the top
  // wall to push a compaction front down) with a loose tolerance: only the final packing
  // matters, not how it got there. Then gravity off, and the study's tolerance under the wall
  // pressure alone.
  Settings prep = study_settings();
  prep.tolerance = 1e-2;
  prep.max_iterations = 50;
  prep.gravity = Vec2(0.0, -0.2);
  auto scene = std::make_unique<BoxScene>(build_box_scene(o, prep));
  World& w = scene->world;
  const int settle_steps = static_cast<int>(2500.0 * std::sqrt(spec.grains / 400.0));
  for (int s = 0; s < settle_steps; ++s)
    w.step();
  // Shear at I = 1e-3 (mean size about 1, density and pressure 1) with the study's settings.
  w.set_settings([&] {
    Settings s = study_settings();
    s.period_length = scene->period;
    s.friction = FrictionTable(spec.friction);
    return s;
  }());
  const double h = w.bodies().position[scene->top].y() - w.bodies().position[scene->bottom].y();
  w.set_dof(scene->top, kX, DofMode::Imposed, 1e-3 * h);
  for (int s = 0; s < 200; ++s)
    w.step();
  spdlog::info("prepared {} grains (lambda up to {}): nu {:.4f}, {} contacts, {:.1f} s",
               spec.grains, spec.lambda_max, solid_fraction(*scene), w.contact_count(),
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  return *cache.emplace(key, std::move(scene)).first->second;
}

}  // namespace granular::bench
