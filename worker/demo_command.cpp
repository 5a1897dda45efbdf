#include "worker/demo_command.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "engine/box_scene.hpp"
#include "protocol/run_params.hpp"

namespace granular {

namespace {

struct DemoArgs {
  int grains = 500;
  double size_span = 0.5;
  double lambda_max = 3.0;
  int compress_steps = 1500;
  int shear_steps = 1500;
  double shear_rate = 1e-2;
  double time_step = 2e-3;
  std::uint64_t seed = 1;
};

struct Phase {
  int steps = 0;
  long iterations = 0;
  int not_converged = 0;
  double max_penetration = 0.0;
  double seconds = 0.0;
};

Phase run_phase(BoxScene& scene, int steps, const char* name) {
  Phase ph;
  const auto t0 = std::chrono::steady_clock::now();
  for (int s = 0; s < steps; ++s) {
    const StepReport r = scene.world.step();
    ++ph.steps;
    ph.iterations += r.iterations;
    ph.not_converged += r.converged ? 0 : 1;
    ph.max_penetration = std::max(ph.max_penetration, r.max_penetration);
    if ((s + 1) % 100 == 0 || s + 1 == steps) {
      const double el =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::fprintf(stderr, "\r%s: step %d/%d  contacts %d  NLGS %d it  nu %.4f  %.0f steps/s   ",
                   name, s + 1, steps, r.contacts, r.iterations, solid_fraction(scene),
                   (s + 1) / std::max(el, 1e-9));
    }
  }
  std::fprintf(stderr, "\n");
  ph.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return ph;
}

nlohmann::json to_json(const Phase& p) {
  return {{"steps", p.steps},
          {"mean_nlgs_iterations", p.steps ? double(p.iterations) / p.steps : 0.0},
          {"steps_not_converged", p.not_converged},
          {"max_penetration_over_dmin", p.max_penetration},
          {"wall_seconds", p.seconds},
          {"steps_per_second", p.seconds > 0 ? p.steps / p.seconds : 0.0}};
}

int run_demo(const DemoArgs& a) {
  BoxSceneOptions o;
  o.grains = a.grains;
  o.size_span = a.size_span;
  o.lambda_max = a.lambda_max;
  o.seed = a.seed;
  Settings s;
  s.time_step = a.time_step;
  s.tolerance = 1e-4;
  s.max_iterations = 2000;
  BoxScene scene = build_box_scene(o, s);
  spdlog::info("demo scene: {} grains (S = {}, lambda 1..{}), period {:.2f}", a.grains, a.size_span,
               a.lambda_max, scene.period);

  const Phase compress = run_phase(scene, a.compress_steps, "compress");
  const double nu_compressed = solid_fraction(scene);
  // Shear: drive the top wall sideways at rate * height.
  const double h = scene.world.bodies().position[scene.top].y();
  scene.world.set_dof(scene.top, kX, DofMode::Imposed, a.shear_rate * h);
  const Phase shear = run_phase(scene, a.shear_steps, "shear");

  std::vector<ContactRecord> contacts;
  scene.world.contact_records(contacts);
  double wall_fx = 0.0, wall_fy = 0.0;
  for (const ContactRecord& c : contacts) {
    if (c.body_b != scene.top) continue;
    const Vec2 f = c.fn * c.normal + c.ft * perp(c.normal);  // on the wall
    wall_fx += f.x();
    wall_fy += f.y();
  }
  nlohmann::json out = {{"scene",
                         {{"grains", a.grains},
                          {"size_span", a.size_span},
                          {"lambda_max", a.lambda_max},
                          {"period", scene.period},
                          {"time_step", a.time_step}}},
                        {"compression", to_json(compress)},
                        {"solid_fraction_after_compression", nu_compressed},
                        {"shear", to_json(shear)},
                        {"solid_fraction_after_shear", solid_fraction(scene)},
                        {"top_wall_friction_ratio", wall_fy != 0.0 ? -wall_fx / wall_fy : 0.0},
                        {"contacts", scene.world.last_report().contacts},
                        {"active_contacts", scene.world.last_report().active_contacts},
                        {"neighbour_rebuilds", scene.world.stats().neighbour_rebuilds}};
  std::cout << out.dump(2) << std::endl;
  return 0;
}

}  // namespace

void register_demo_command(CLI::App& app) {
  auto args = std::make_shared<DemoArgs>();
  CLI::App* cmd =
      app.add_subcommand("demo", "Run the built-in engine demo scene and print a summary");
  cmd->add_option("--grains", args->grains, "Number of grains")->check(CLI::Range(10, 200000));
  cmd->add_option("--size-span", args->size_span, "Size span S")
      ->check(CLI::Range(0.0, kMaxSizeSpan));
  cmd->add_option("--lambda-max", args->lambda_max, "Largest elongation")
      ->check(CLI::Range(1.0, 10.0));
  cmd->add_option("--compress-steps", args->compress_steps, "Steps of compression")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--shear-steps", args->shear_steps, "Steps of shear")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--time-step", args->time_step, "Time step")->check(CLI::PositiveNumber);
  cmd->add_option("--seed", args->seed, "Random seed");
  cmd->callback([args] { std::exit(run_demo(*args)); });
}

}  // namespace granular
