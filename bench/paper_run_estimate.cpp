// The cost of the paper's full run (10 000 grains to 400 % strain at I = 1e-3), measured for a
// few steps of a dense sheared packing with the given solver settings and extrapolated:
//
//   ./build/bench/paper_run_estimate --dt 2e-3 --tol 1.666e-4 --cap 10000 --threads 2
//   ./build/bench/paper_run_estimate --method anderson --threads 2
//   ./build/bench/paper_run_estimate --method anderson --threads 2 --hot-rows 0.05
//
// The packing is the benchmarks' (bench/dense_packing.hpp: S = 0.5, elongation 1 to 5 growing
// with size, mu 0.4, sheared at I = 1e-3), prepared once and cached. The shear rate is
// gamma_dot = I sqrt(P / rho) / <d> = I in the packing's units, so the run takes
// strain / (I dt) steps; the estimate is that count times the measured seconds per step.
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <cstdio>
#include <string>

#include "bench/dense_packing.hpp"

using namespace granular;

int main(int argc, char** argv) {
  CLI::App app{"Extrapolated wall time of a full run from a few measured steps"};
  int grains = 10000, threads = 1, steps = 5, cap = 10000;
  double dt = 2e-3, tol = 1.666e-4, strain = 4.0, inertial = 1e-3;
  app.add_option("--grains", grains, "Grains of the packing")
      ->check(CLI::Range(100, 200000))
      ->capture_default_str();
  app.add_option("--dt", dt, "Time step")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--tol", tol, "NLGS tolerance")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--cap", cap, "NLGS sweep cap")
      ->check(CLI::Range(1, 10000000))
      ->capture_default_str();
  app.add_option("--threads", threads, "Threads of the sweep")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_option("--steps", steps, "Steps measured")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  app.add_option("--strain", strain, "Target strain")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--inertial", inertial, "Inertial number")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  std::string method = "nlgs";
  app.add_option("--method", method, "Contact solve: nlgs or anderson")
      ->check(CLI::IsMember({"nlgs", "anderson"}))
      ->capture_default_str();
  double hot_rows = Settings{}.hot_row_fraction;
  auto* hot_option =
      app.add_option("--hot-rows", hot_rows,
                     "Settings::hot_row_fraction of the accelerated solve (engine/hot_rows.hpp)")
          ->check(CLI::Range(0.0, 1.0))
          ->capture_default_str();
  int block_rows = Settings{}.sweep_block_rows;
  app.add_option("--block-rows", block_rows,
                 "Settings::sweep_block_rows (0: unblocked; engine/nlgs.hpp)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (hot_option->count() > 0 && hot_rows > 0.0 && method != "anderson") {
    spdlog::error("--hot-rows {} needs --method anderson (NLGS has no hot rows)", hot_rows);
    return 2;
  }

  BoxScene scene = bench::dense_sheared_packing({grains});
  World& w = scene.world;
  Settings s = w.settings();
  s.time_step = dt;
  s.tolerance = tol;
  s.max_iterations = cap;
  s.solver = method == "anderson" ? ContactSolver::Anderson : ContactSolver::Nlgs;
  s.hot_row_fraction = hot_rows;
  s.sweep_block_rows = block_rows;
  w.set_settings(s);
  w.set_threads(threads);
  w.step();  // the first step after a change of settings is not typical: not counted
  double seconds = 0.0, sweeps = 0.0, capped = 0.0;
  for (int k = 0; k < steps; ++k) {
    const StepReport r = w.step();
    seconds += r.seconds_total;
    sweeps += r.iterations;
    capped += r.converged ? 0.0 : 1.0;
  }
  const double per_step = seconds / steps;
  const double total_steps = strain / (inertial * dt);
  // What applies: NLGS has no hot rows; the accelerated solve with them, and any solve on several
  // threads, sweeps unblocked.
  const bool hot = method == "anderson" && hot_rows > 0.0;
  char hot_text[32] = "off";
  if (hot) std::snprintf(hot_text, sizeof hot_text, "%g", hot_rows);
  const std::string block_text = (hot || threads > 1 || block_rows == 0)
                                     ? std::string("unblocked")
                                     : "in blocks of " + std::to_string(block_rows) + " rows";
  std::printf(
      "%d grains, %s, dt %.3g, tol %.3g, cap %d, hot rows %s, sweeps %s, %d thread(s): "
      "%.3f s/step, %.0f sweeps/step, %.0f %% of the measured steps at the cap; %.3g steps to "
      "strain %.3g at I %.3g: %.1f h (%.1f days)\n",
      grains, method.c_str(), dt, tol, cap, hot_text, block_text.c_str(), threads, per_step,
      sweeps / steps, 100.0 * capped / steps, total_steps, strain, inertial,
      per_step * total_steps / 3600.0, per_step * total_steps / 86400.0);
  return 0;
}
