// Engine benchmarks on dense sheared packings (S = 0.5, mixed disks and RCR with lambda 1..5,
// mu = 0.4, inertial number 1e-3): cost of an NLGS sweep per contact, detection per grain,
// the share of a step spent in detection, and what each "skip" saves.
//
//   ./build/bench/engine_bench --benchmark_repetitions=3 --benchmark_report_aggregates_only
//
// The packings are prepared at the first use in the process (this takes a while for 10 000
// grains) and copied for each benchmark.
#include <benchmark/benchmark.h>
#include <spdlog/spdlog.h>

#include <vector>

#include "bench/dense_packing.hpp"

namespace granular::bench {
namespace {

// Per contact per sweep: two steps with the same state and sweep caps k1 < k2 (no convergence
// possible, one check at the end); the difference in solve time over the extra sweeps.
void BM_NlgsSweep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const BoxScene& base = dense_sheared_packing({n});
  double per_contact_iteration = 0.0, contacts = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    BoxScene a = base, b = base;
    Settings s = a.world.settings();
    s.tolerance = 1e-300;
    s.max_iterations = s.check_every = 20;
    a.world.set_settings(s);
    s.max_iterations = s.check_every = 220;
    b.world.set_settings(s);
    state.ResumeTiming();
    const StepReport ra = a.world.step();
    const StepReport rb = b.world.step();
    per_contact_iteration = (rb.seconds_solve - ra.seconds_solve) / (200.0 * rb.contacts);
    contacts = rb.contacts;
  }
  state.counters["ns_per_contact_iteration"] = per_contact_iteration * 1e9;
  state.counters["contacts"] = contacts;
}
BENCHMARK(BM_NlgsSweep)
    ->Arg(1000)
    ->Arg(4000)
    ->Arg(10000)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);

// Dense shear with the study's settings: steps per second, NLGS iterations per step, solve
// time per contact per iteration (everything in the solve: Delassus blocks, sweeps, checks),
// detection time per grain per step and its share of the step.
void BM_DenseShear(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  BoxScene scene = dense_sheared_packing({n});
  double det = 0.0, solve = 0.0, total = 0.0, contact_iterations = 0.0, iterations = 0.0;
  double steps = 0;
  for (auto _ : state) {
    const StepReport r = scene.world.step();
    det += r.seconds_detection;
    solve += r.seconds_solve;
    total += r.seconds_total;
    iterations += r.iterations;
    contact_iterations += double(r.iterations) * r.contacts;
    ++steps;
  }
  state.counters["steps_per_s"] = steps / total;
  state.counters["nlgs_iterations"] = iterations / steps;
  state.counters["solve_ns_per_contact_iteration"] = solve / contact_iterations * 1e9;
  state.counters["detection_ns_per_grain"] = det / steps / n * 1e9;
  state.counters["detection_share_pct"] = 100.0 * det / total;
}
BENCHMARK(BM_DenseShear)
    ->Arg(1000)
    ->Arg(4000)
    ->Arg(10000)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(3.0);

// Detection only, with and without the neighbour list's reuse (skin 0 rebuilds every step).
void BM_Detection(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const bool reuse = state.range(1) != 0;
  BoxScene scene = dense_sheared_packing({n});
  Settings s = scene.world.settings();
  if (!reuse) s.neighbour_skin = 0.0;
  s.max_iterations = s.check_every = 1;  // keep the solve out of the way
  scene.world.set_settings(s);
  double det = 0.0;
  double steps = 0, rebuilds = 0;
  for (auto _ : state) {
    const StepReport r = scene.world.step();
    det += r.seconds_detection;
    rebuilds += r.neighbour_rebuild ? 1 : 0;
    ++steps;
  }
  state.counters["detection_ns_per_grain"] = det / steps / n * 1e9;
  state.counters["rebuild_fraction"] = double(rebuilds) / steps;
}
BENCHMARK(BM_Detection)->ArgsProduct({{1000, 10000}, {1, 0}})->Unit(benchmark::kMillisecond);

// A disks-only scene skips the RCR code: the same scene with the general shape dispatch forced.
void BM_DisksOnlyDetection(benchmark::State& state) {
  const bool general = state.range(0) != 0;
  BoxScene scene = dense_sheared_packing({4000, 0.5, 1.0});
  Settings s = scene.world.settings();
  s.max_iterations = s.check_every = 1;
  s.neighbour_skin = 0.0;  // rebuild every step: the whole detection path each time
  scene.world.set_settings(s);
  scene.world.force_general_shape_paths(general);
  double det = 0.0;
  double steps = 0;
  for (auto _ : state) {
    det += scene.world.step().seconds_detection;
    ++steps;
  }
  state.counters["detection_ns_per_grain"] = det / steps / 4000 * 1e9;
}
BENCHMARK(BM_DisksOnlyDetection)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// Output data (contact points and forces) is assembled only when asked: its cost per call,
// to set beside a step's.
void BM_ContactRecords(benchmark::State& state) {
  const BoxScene& scene = dense_sheared_packing({static_cast<int>(state.range(0))});
  std::vector<ContactRecord> records;
  for (auto _ : state) {
    scene.world.contact_records(records);
    benchmark::DoNotOptimize(records.data());
  }
  state.counters["contacts"] = double(records.size());
}
BENCHMARK(BM_ContactRecords)->Arg(1000)->Arg(10000)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace granular::bench

int main(int argc, char** argv) {
  spdlog::set_level(spdlog::level::info);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
