// Geometric deposition: the grains of a sample dropped one by one into a box periodic in x,
// without any overlap (docs/protocol.md, step 2).
//
// The box spans x in [0, period) and has its floor at y = 0. Each grain gets a random
// orientation (angle uniform in [0, pi)) and falls vertically until it first touches the floor
// or a grain already in place (across the periodic boundary too); there it stops, without
// rolling. It is dropped at `trials` random x positions (same orientation) and kept at the
// lowest of the landing heights: the lowest potential energy of those tried.
//
// Why several trials. Dropping each grain once at a random x (ballistic deposition, sticking at
// first contact) builds a tenuous, branching packing: solid fraction 0.32 for disks and 0.24 for
// lambda up to 5 (measured, 2000 grains, any S). Compressing that to ~0.8 would be a long
// collapse. Keeping the lowest of 32 drops fills the holes a single drop misses and
// gives 0.71-0.73 for disks and 0.62-0.63 for lambda up to 5, at the cost of 32 drops per grain
// (10 000 grains at S = 0.9, lambda_max = 5 deposit in ~0.06 s). The choice is over x only, not
// orientation, so the orientations stay isotropic.
//
// Order. The grains fall in a random order, not largest first. Largest first packs no better
// (measured: within 0.015 of the random order's solid fraction) and segregates the sample by
// size: the area-weighted mean normalised size falls from 0.88 in the bottom quarter of the
// height to 0.12 in the top one, which compression does not undo. A random order keeps it at
// 0.5 in every quarter, up to sampling noise.
//
// Exactness. Every grain is a capsule (a core segment swept by a disk), so the centres at which
// grain G overlaps obstacle O form the interior of the Minkowski sum of a parallelogram (O's core
// minus G's core) and a disk of radius rG + rO: a convex set. Along G's vertical line the
// heights of overlap are an interval, and G comes to rest at its top, found in closed form from
// the four edges of the parallelogram. The landing height is the highest of these tops and of
// the floor's, plus a clearance of 1e-9 of G's size so that rounding never leaves an overlap.
#pragma once

#include <cstdint>
#include <vector>

#include "geometry/vec2.hpp"
#include "protocol/sample.hpp"

namespace granular {

struct PlacedGrain {
  Vec2 position;  // centre, x wrapped into [0, period)
  double angle;   // of the core axis from the x axis, in [0, pi)
  double d;
  double lambda;
};

struct Deposit {
  std::vector<PlacedGrain> grains;  // grains[i] is the input grain i, whatever the drop order
  double period;
  double height;  // the top of the highest grain above the floor y = 0
};

inline constexpr int kDepositionTrials = 32;

// Deposits `grains` (any order; the drop order is a random permutation) in a box of the given
// period, each grain kept at the lowest of `trials` drops. Deterministic for a seed: the drop
// order, orientations and x positions come from a std::mt19937_64 seeded from `seed` (mixed, so
// that the same seed as draw_grains' gives an unrelated stream); only cos and sin of the angles
// come from the platform's libm. Throws std::invalid_argument when the period is not positive
// and finite, trials is outside [1, 10000], a grain has d <= 0 or lambda < 1 (or a non-finite
// one), or a grain is not shorter than half the period (the engine's condition for the minimum
// image, which the deposition relies on too).
Deposit deposit_grains(const std::vector<GrainDraw>& grains, double period, std::uint64_t seed,
                       int trials = kDepositionTrials);

// The period for which the packed sample (solid fraction about 0.8) is `aspect` times wider than
// high, and at least 3 times the longest grain (so any grain is narrower than half of it, with
// room for one to pass another across the boundary). Throws std::invalid_argument on an empty
// sample or an aspect that is not positive and finite.
double suggested_period(const std::vector<GrainDraw>& grains, double aspect = 1.0);

// Total area of the grains: sum of rcr_area(d, lambda).
double total_area(const std::vector<GrainDraw>& grains);

// Grain area over period * height.
double solid_fraction(const Deposit& deposit);

}  // namespace granular
