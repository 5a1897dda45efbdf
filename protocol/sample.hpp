// Drawing the grains of a sample (docs/protocol.md, step 1): sizes uniform by area
// between dmin and dmax, elongation tied to size by case A, B or a custom table.
//
// Sizes. With the mean size d_bar = (dmin + dmax) / 2 (the midpoint of the size range, which
// is the "mean size" of docs/protocol.md: dmin = d_bar (1 - S), dmax = d_bar (1 + S)), a grain's
// normalised size is u = (d - dmin) / (dmax - dmin) in [0, 1]. The study's unit of length is
// d_bar = 1. It is not the number mean <d> (number_mean_size), which is what the inertial number
// uses: with many small grains <d> is well below d_bar.
//
// "Uniform by area" means the fraction of the total grain area held by grains with u in any
// interval is the length of that interval. A grain's area A(u) = d^2 (pi/4 + lambda(u) - 1)
// depends on u, so the number density of u is proportional to 1 / A(u).
//
// At S = 0 (dmin = dmax) u is a latent variable: d = d_bar for every grain and lambda is still
// drawn from u, so the sample still spans lambda_min..lambda_max, with areas uniform in u.
// Cases A and B then give the same sample (see draw_grains).
//
// A custom grading (RunParams::psd, a table of (u, passing): the share of the grains' area
// below u, linear in between) replaces "uniform by area": the area share of an interval of u is
// the table's rise over it, so the number density of u is proportional to the table's slope
// over A(u). The table (0, 0), (1, 1) is the uniform grading. At S = 0 the table is not used.
#pragma once

#include <cstdint>
#include <random>
#include <utility>
#include <vector>

#include "protocol/run_params.hpp"

namespace granular {

// Reproducible random numbers: std::mt19937_64's sequence is fixed by the standard, but the
// standard distributions and std::shuffle are implementation-defined, so a sample drawn with
// them could differ between standard libraries. These are the only ways samples use it.

// A double in [0, 1) from the 53 high bits of one draw.
inline double uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

// An integer in [0, n), n >= 1, without modulo bias (rejection of the incomplete last block).
inline std::uint64_t uniform_below(std::mt19937_64& rng, std::uint64_t n) {
  const std::uint64_t limit = UINT64_MAX - UINT64_MAX % n;  // a multiple of n
  std::uint64_t x = rng();
  while (x >= limit)
    x = rng();
  return x % n;
}

// Fisher-Yates shuffle.
template <typename T>
void shuffle_in_place(std::vector<T>& v, std::mt19937_64& rng) {
  for (std::size_t i = v.size(); i > 1; --i) {
    const auto j = static_cast<std::size_t>(uniform_below(rng, i));
    std::swap(v[i - 1], v[j]);
  }
}

struct GrainDraw {
  double d;       // size: the width of the grain, the diameter of a disk
  double lambda;  // elongation: length / d, 1 for a disk
};

// lambda at normalised size u in [0, 1] (clamped):
//   A:      lambda_min + u (lambda_max - lambda_min)
//   B:      lambda_min + (1 - u) (lambda_max - lambda_min)
//   Custom: linear interpolation of p.custom_lambda in u, constant beyond its first and last
//           points.
// Does not validate p (draw_grains does).
double lambda_of_u(const RunParams& p, double u);

// p.particles grains drawn with a std::mt19937_64 seeded with p.seed, in random order.
// Uses p.shape_case, size_span, lambda_min, lambda_max (cases A and B), custom_lambda (case
// Custom), psd, particles and seed; nothing else.
//
// Sampling: the number distribution function F(u) of u (density proportional to 1 / A(u), times
// the grading's slope with a psd table) is
// tabulated on a fine grid and inverted; grain k takes the quantile u = F^-1((k + j) / N) with
// ONE random offset j in [0, 1) shared by all k (systematic sampling). Every interval of u then
// holds the expected number of grains rounded up or down, so its realised area share is off by
// at most about one grain's area: 10 size classes hold 10 % each within 0.5 % relative at
// N = 5000 and S = 0.5. Where a class is worth only a grain or two (N = 1000, S = 0.9, case A,
// lambda_max = 5: the largest tenth of the sizes is 1.4 grains, each ~7 % of the total area) no
// sampling can do better than that rounding (~25 % of that class's share). An independent
// offset per stratum was worse (worst class 5.0 % off on average over 30 seeds at N = 1000,
// S = 0.5, case A, against 3.7 %), and placing grains at quantiles of the cumulative area was
// no better (4.9 % with a random offset per grain, 3.7 % with a shared one). The order is then
// shuffled (Fisher-Yates).
//
// At S = 0 the latent u is drawn with density 1 / A(u) as above. For case B, lambda from 1 - u
// with u drawn by case B's areas is the same as lambda from v = 1 - u with v drawn by case A's
// areas; the draw uses v, so A and B give bit-identical samples for the same seed.
//
// Reproducible bit for bit across platforms: the generator is specified exactly by the standard,
// doubles and the shuffle are made from it by hand (std::uniform_real_distribution and
// std::shuffle are implementation-defined), and the arithmetic uses no libm function.
//
// Throws std::invalid_argument naming the field: size_span outside [0, 0.95]; for cases A and
// B lambda_min < 1 or lambda_max outside [lambda_min, 10]; for case Custom custom_lambda empty,
// u outside [0, 1] or not strictly ascending, lambda outside [1, 10]; a psd of fewer than 2
// points, not from (0, 0) to (1, 1), u not strictly ascending or passing decreasing; particles
// outside [1, 200000]; mean_size not positive and finite.
std::vector<GrainDraw> draw_grains(const RunParams& p, double mean_size = 1.0);

// The number mean <d> of the sizes (the length of the inertial number); 0 for no grains.
double number_mean_size(const std::vector<GrainDraw>& grains);

// How many of its longest grains a packed sample must be at least wide and high to represent its
// size span: a run whose packed cell is narrower is refused at study validation. Why 2.5: the
// compression holds the period at 2.1 longest grains (plus the contact detection margins,
// SimpleShear::period_floor) because the broad phase needs every grain narrower than half the
// period, and run health warns below 2 longest grains (thin_sample). At 2.5 a sample reaches its
// packed state with the period above that floor, so a study that validation accepts is neither
// held at the floor nor warned about, while a default 1 000-grain study stays valid up to
// S = 0.6 in case A (lambda 1 to 5) and at every S in case B.
inline constexpr double kMinCellInLongestGrains = 2.5;

// The scale of the samples p draws, from its size distribution alone (no grains drawn):
//   longest     the longest grain length lambda(u) d(u) over u in [0, 1] (no drawn grain is
//               longer: the systematic sampling stops short of u = 1);
//   mean_area   the expected area of a grain, 1 / integral of w(u) / A(u) du (w the grading's
//               area density: 1 for the uniform grading, the psd table's slope);
//   min_particles  the fewest grains whose packed sample (solid fraction 0.8, as wide as high)
//               is kMinCellInLongestGrains longest grains wide and high:
//               ceil(0.8 (k longest)^2 / mean_area).
// Uses the fields draw_grains uses except particles and seed, and validates them as it does.
struct SampleScale {
  double longest = 0.0;
  double mean_area = 0.0;
  int min_particles = 0;
};
SampleScale sample_scale(const RunParams& p, double mean_size = 1.0);

}  // namespace granular
