#include "bench/dense_packing.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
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
  using Key = std::tuple<int, double, double, double, bool>;
  static std::map<Key, std::unique_ptr<BoxScene>> cache;
  const Key key{spec.grains, spec.size_span, spec.lambda_max, spec.friction, spec.case_b};
  if (auto it = cache.find(key); it != cache.end()) return *it->second;

  // Prepared packings are kept on disk between runs (a 10 000-grain one takes minutes);
  // GRANULAR_BENCH_CACHE names the folder, and changing the preparation below needs a new
  // kPreparation so old files are not reused.
  constexpr int kPreparation = 2;  // 2: world snapshot format 2
  const char* dir_env = std::getenv("GRANULAR_BENCH_CACHE");
  const std::filesystem::path dir = dir_env ? dir_env : "/tmp/granular-bench-cache";
  std::ostringstream file_name;
  file_name << "packing-v" << kPreparation << "-n" << spec.grains << "-S" << spec.size_span << "-l"
            << spec.lambda_max << "-mu" << spec.friction << (spec.case_b ? "-B" : "") << ".world";
  const std::filesystem::path file = dir / file_name.str();
  if (std::ifstream in(file, std::ios::binary); in) {
    try {
      BoxScene loaded{World::load(in), 0, 0, 0.0, 0.0};
      // The walls are the first and the last body of a box scene.
      const BodyTable& b = loaded.world.bodies();
      loaded.bottom = 0;
      loaded.top = static_cast<BodyId>(b.size() - 1);
      loaded.period = loaded.world.period_length();
      for (BodyId i = 0; i < b.size(); ++i)
        if (!b.has_wall[i]) loaded.grain_area += b.mass[i];  // density 1
      spdlog::info("loaded prepared packing {}", file.string());
      return *cache.emplace(key, std::make_unique<BoxScene>(std::move(loaded))).first->second;
    } catch (const std::exception& e) {
      spdlog::warn("ignoring {}: {}", file.string(), e.what());
    }
  }

  const auto t0 = std::chrono::steady_clock::now();
  BoxSceneOptions o;
  o.grains = spec.grains;
  o.size_span = spec.size_span;
  o.lambda_max = spec.lambda_max;
  o.friction = spec.friction;
  o.elongation_falls = spec.case_b;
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
  spdlog::info("prepared {} grains (lambda up to {}{}): nu {:.4f}, {} contacts, {:.1f} s",
               spec.grains, spec.lambda_max, spec.case_b ? ", on the smallest" : "",
               solid_fraction(*scene), w.contact_count(),
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (std::ofstream out(file, std::ios::binary); out) scene->world.save(out);
  return *cache.emplace(key, std::move(scene)).first->second;
}

}  // namespace granular::bench
