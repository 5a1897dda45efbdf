// Cost of the microstructure analysis (docs/analysis.md, "Cost"):
//  - every descriptor of one frame of a dense sheared packing (10 000 grains: target < 50 ms
//    on one core), with the parts that make it up;
//  - the shear protocol's own metrics (stress every step; solid fraction, q/p, Z and c0 once
//    per time-series row) as a share of a step (target < 2 %).
//
//   ./build/bench/analysis_bench --benchmark_repetitions=3 --benchmark_report_aggregates_only
//
// The packings are those of engine_bench (bench/dense_packing.hpp), cached on disk.
#include <benchmark/benchmark.h>

#include <chrono>
#include <vector>

#include "analysis/frame_analysis.hpp"
#include "bench/dense_packing.hpp"
#include "protocol/capture_frame.hpp"
#include "protocol/world_connectivity.hpp"
#include "protocol/world_stress.hpp"

namespace granular::bench {
namespace {

const Frame& dense_frame(int grains) {
  static std::vector<std::pair<int, Frame>> cache;
  for (const auto& [n, f] : cache)
    if (n == grains) return f;
  const BoxScene& scene = dense_sheared_packing({grains});
  std::vector<ContactRecord> records;
  scene.world.contact_records(records);
  cache.emplace_back(grains, capture_frame(scene.world, records));
  return cache.back().second;
}

void BM_AnalyzeFrame(benchmark::State& state) {
  const Frame& f = dense_frame(static_cast<int>(state.range(0)));
  const AnalysisOptions options;
  int branches = 0;
  for (auto _ : state) {
    const FrameAnalysis a = analyze_frame(f, options);
    branches = a.active_branches;
    benchmark::DoNotOptimize(a.q_over_p_root);
  }
  state.counters["contact_points"] = double(f.contacts.size());
  state.counters["branches"] = branches;
}
BENCHMARK(BM_AnalyzeFrame)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);

// The parts: validation, stress, the contact network, the fabric (distributions and both fits).
void BM_FrameValidate(benchmark::State& state) {
  const Frame& f = dense_frame(static_cast<int>(state.range(0)));
  for (auto _ : state)
    f.validate();
}
BENCHMARK(BM_FrameValidate)->Arg(10000)->Unit(benchmark::kMillisecond);

void BM_FrameStress(benchmark::State& state) {
  const Frame& f = dense_frame(static_cast<int>(state.range(0)));
  for (auto _ : state)
    benchmark::DoNotOptimize(frame_stress(f));
}
BENCHMARK(BM_FrameStress)->Arg(10000)->Unit(benchmark::kMillisecond);

void BM_ContactNetwork(benchmark::State& state) {
  const Frame& f = dense_frame(static_cast<int>(state.range(0)));
  ContactNetwork n;
  for (auto _ : state) {
    build_contact_network(f, {}, n);
    benchmark::DoNotOptimize(n.coordination);
  }
}
BENCHMARK(BM_ContactNetwork)->Arg(10000)->Unit(benchmark::kMillisecond);

void BM_Fabric(benchmark::State& state) {
  const Frame& f = dense_frame(static_cast<int>(state.range(0)));
  ContactNetwork n;
  build_contact_network(f, {}, n);
  for (auto _ : state) {
    FabricAccumulator acc(36);
    acc.add(f, n);
    benchmark::DoNotOptimize(acc.fit(FitMethod::Moments));
    benchmark::DoNotOptimize(acc.fit(FitMethod::LeastSquares));
  }
}
BENCHMARK(BM_Fabric)->Arg(10000)->Unit(benchmark::kMillisecond);

void BM_CaptureFrame(benchmark::State& state) {
  const BoxScene& scene = dense_sheared_packing({static_cast<int>(state.range(0))});
  std::vector<ContactRecord> records;
  for (auto _ : state) {
    scene.world.contact_records(records);
    benchmark::DoNotOptimize(capture_frame(scene.world, records));
  }
}
BENCHMARK(BM_CaptureFrame)->Arg(10000)->Unit(benchmark::kMillisecond);

// The shear protocol's metrics against the step they measure. Per step (SimpleShear::accumulate)
// the contact records and the stress; per row (SimpleShear::measure) the same plus
// connectivity(). At the study's settings a row is every 0.01 of strain, i.e.
// 0.01 / (I / <d> * dt) = 5000 steps (I = 1e-3, <d> = 1, dt = 2e-3).
void BM_ProtocolMetricsShare(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  BoxScene scene = dense_sheared_packing({n});
  constexpr double steps_per_row = 0.01 / (1e-3 * 2e-3);
  using clock = std::chrono::steady_clock;
  double step_s = 0.0, per_step_s = 0.0, per_row_s = 0.0;
  int steps = 0;
  std::vector<ContactRecord> records;
  const auto& y = scene.world.bodies().position;
  const double volume = scene.period * (y[scene.top].y() - y[scene.bottom].y());
  for (auto _ : state) {
    const auto t0 = clock::now();
    scene.world.step();
    const auto t1 = clock::now();
    scene.world.contact_records(records);
    const StressState s = contact_stress(scene.world, records, volume);
    benchmark::DoNotOptimize(s);
    const auto t2 = clock::now();
    scene.world.contact_records(records);
    benchmark::DoNotOptimize(contact_stress(scene.world, records, volume));
    const Connectivity c = connectivity(scene.world, records);
    benchmark::DoNotOptimize(c);
    const auto t3 = clock::now();
    step_s += std::chrono::duration<double>(t1 - t0).count();
    per_step_s += std::chrono::duration<double>(t2 - t1).count();
    per_row_s += std::chrono::duration<double>(t3 - t2).count();
    ++steps;
  }
  const double step = step_s / steps, metrics = per_step_s / steps, row = per_row_s / steps;
  state.counters["step_ms"] = step * 1e3;
  state.counters["per_step_metrics_us"] = metrics * 1e6;
  state.counters["per_row_metrics_us"] = row * 1e6;
  state.counters["share_pct"] = 100.0 * (metrics + row / steps_per_row) / step;
  // The same if a row were taken every step (the worst case).
  state.counters["share_if_row_every_step_pct"] = 100.0 * (metrics + row) / step;
}
BENCHMARK(BM_ProtocolMetricsShare)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ProtocolMetricsShare)->Arg(10000)->Iterations(3)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace granular::bench
