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
// possible, one check at the end); the difference in solve time over the extra row passes. The
// second argument is the thread count of the sweep (wall time: on 2 threads, half the cost
// at a perfect speed-up), the third the rows per block of the blocked schedule (nlgs.hpp;
// 0: unblocked). The packings are snapshots older than the schedule, so it is set here.
void BM_NlgsSweep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  const int block = static_cast<int>(state.range(2));
  const BoxScene& base = dense_sheared_packing({n});
  double per_contact_iteration = 0.0, contacts = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    BoxScene a = base, b = base;
    a.world.set_threads(threads);
    b.world.set_threads(threads);
    Settings s = a.world.settings();
    s.tolerance = 1e-300;
    s.sweep_block_rows = block;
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
    ->ArgNames({"grains", "threads", "block"})
    ->Args({1000, 1, 4000})
    ->Args({4000, 1, 0})
    ->Args({4000, 1, 4000})
    ->Args({10000, 1, 0})
    ->Args({10000, 1, 2000})
    ->Args({10000, 1, 4000})
    ->Args({1000, 2, 4000})
    ->Args({4000, 2, 4000})
    ->Args({10000, 2, 0})
    ->Args({10000, 2, 4000})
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

// The parallel speed-up, measured within one run: the same sheared state stepped on 1 and on 2
// threads, a step of each in turn (so both see the same machine load), for `steps` steps. The
// two runs drift apart by the visiting order only; their iterations per step are reported next
// to the wall-time ratio, and the partition's shares of the contacts.
void BM_ParallelSpeedup(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int steps = static_cast<int>(state.range(1));
  const int threads = static_cast<int>(state.range(2));
  const BoxScene& base = dense_sheared_packing({n});
  double t1 = 0.0, t2 = 0.0, it1 = 0.0, it2 = 0.0, solve1 = 0.0, solve2 = 0.0;
  double interface_share = 0.0, rest_share = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    BoxScene one = base, many = base;
    many.world.set_threads(threads);
    state.ResumeTiming();
    for (int k = 0; k < steps; ++k) {
      const StepReport a = one.world.step();
      const StepReport b = many.world.step();
      t1 += a.seconds_total;
      t2 += b.seconds_total;
      solve1 += a.seconds_solve;
      solve2 += b.seconds_solve;
      it1 += a.iterations;
      it2 += b.iterations;
      const PartitionStats& p = *many.world.last_partition();
      int strip = 0, iface = 0;
      for (int t = 0; t < threads; ++t) {
        strip += p.strip_rows[std::size_t(t)];
        iface += p.interface_rows[std::size_t(t)];
      }
      const double total = strip + iface + p.rest_rows;
      interface_share += iface / total;
      rest_share += p.rest_rows / total;
    }
  }
  const double k = double(state.iterations()) * steps;
  state.counters["speedup_step"] = t1 / t2;
  state.counters["speedup_solve"] = solve1 / solve2;
  state.counters["iterations_1"] = it1 / k;
  state.counters["iterations_n"] = it2 / k;
  state.counters["steps_per_s_1"] = k / t1;
  state.counters["steps_per_s_n"] = k / t2;
  state.counters["interface_pct"] = 100.0 * interface_share / k;
  state.counters["serial_pct"] = 100.0 * rest_share / k;
}
BENCHMARK(BM_ParallelSpeedup)
    ->Args({1000, 40, 2})
    ->Args({4000, 6, 2})
    ->Args({10000, 2, 2})
    ->Unit(benchmark::kSecond)
    ->Iterations(1);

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

// Contacts that persist from one step to the next start from their last impulse (the warm
// start): the same sheared state stepped with the scene's warm start and with none, NLGS sweeps
// per step and solve time compared.
void BM_WarmStart(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const bool warm = state.range(1) != 0;
  BoxScene scene = dense_sheared_packing({n});
  Settings s = scene.world.settings();
  if (!warm) s.warm_start_scale = 0.0;
  scene.world.set_settings(s);
  double iterations = 0.0, solve = 0.0, steps = 0.0;
  for (auto _ : state) {
    const StepReport r = scene.world.step();
    iterations += r.iterations;
    solve += r.seconds_solve;
    ++steps;
  }
  state.counters["nlgs_iterations"] = iterations / steps;
  state.counters["solve_ms_per_step"] = 1e3 * solve / steps;
}
BENCHMARK(BM_WarmStart)
    ->Args({1000, 1})
    ->Args({1000, 0})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(20);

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
