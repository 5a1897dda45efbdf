// Broad phase on dense polydisperse samples: bounding boxes of randomly placed (so possibly
// overlapping), randomly oriented capsules covering 85% of the area, sizes uniform by area
// over a size ratio of 19, elongation up to 5. The boxes are numbered in random spatial
// order, the worst case for memory locality. "per_box" is the time per call over the box count.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include "engine/broad_phase.hpp"

namespace granular {
namespace {

struct Sample {
  std::vector<Aabb> boxes;
  Period period;
};

Sample make_sample(std::size_t n, double size_ratio, double max_elongation, bool periodic) {
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  struct Grain {
    double d, elongation, angle;
  };
  std::vector<Grain> grains(n);
  double area = 0.0;
  for (Grain& g : grains) {
    // Number density ~ 1/d^2: every size class holds the same area.
    g.d = 1.0 / (1.0 - u01(rng) * (1.0 - 1.0 / size_ratio));
    g.elongation = 1.0 + (max_elongation - 1.0) * u01(rng);
    g.angle = std::numbers::pi * u01(rng);
    area += std::numbers::pi * g.d * g.d / 4.0 + (g.elongation - 1.0) * g.d * g.d;
  }
  const double side = std::sqrt(area / 0.85);
  Sample s;
  if (periodic) s.period = Period{0.0, side};
  for (const Grain& g : grains) {
    const double r = 0.5 * g.d, h = 0.5 * (g.elongation - 1.0) * g.d;
    // The longest grains cannot be wider than half the period of a small sample.
    const double ex = std::min(h * std::abs(std::cos(g.angle)) + r, 0.24 * side);
    const double ey = h * std::abs(std::sin(g.angle)) + r;
    const double cx = side * u01(rng), cy = side * u01(rng);
    s.boxes.push_back({cx - ex, cy - ey, cx + ex, cy + ey});
  }
  return s;
}

void run(benchmark::State& state, double size_ratio, double max_elongation, bool periodic) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const Sample s = make_sample(n, size_ratio, max_elongation, periodic);
  BroadPhase bp;
  bp.find_pairs(s.boxes, s.period);  // reach steady-state capacity before timing
  for (auto _ : state) {
    bp.find_pairs(s.boxes, s.period);
    benchmark::DoNotOptimize(bp.pairs().data());
  }
  const double nd = static_cast<double>(n);
  // Seconds per box, shown with an SI prefix (e.g. "60n" = 60 ns per box).
  state.counters["per_box"] = benchmark::Counter(
      nd, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["pairs_per_box"] = static_cast<double>(bp.pairs().size()) / nd;
  state.counters["cell"] = bp.cell_size();
}

void BM_PeriodicPolydisperseElongated(benchmark::State& state) {
  run(state, 19.0, 5.0, true);
}
void BM_OpenPolydisperseElongated(benchmark::State& state) {
  run(state, 19.0, 5.0, false);
}
void BM_PeriodicMonodisperseDisks(benchmark::State& state) {
  run(state, 1.0, 1.0, true);
}

BENCHMARK(BM_PeriodicPolydisperseElongated)->Arg(1000)->Arg(10000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_OpenPolydisperseElongated)->Arg(1000)->Arg(10000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PeriodicMonodisperseDisks)->Arg(1000)->Arg(10000)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace granular
