// The scaled samples that practice makes of a coarse prototype when its largest grains do not
// fit the test (docs/protocol.md, "Scaled samples"), each as the run that draws it.
//
// The prototype is a run of case A or B with the uniform grading (protocol/sample.hpp): sizes
// dmin = 1 - S to dmax = 1 + S in its unit d_bar = 1, lambda linear in the normalised size u.
// The cut d_c = dmin + cut (dmax - dmin) is the largest size the scaled samples may hold, and
// every method below keeps to it:
//
//   scalping     the grains above d_c are removed; the rest keep their sizes (a uniform grading
//                from dmin to d_c);
//   replacement  the same, and the removed area is put back as grains of the band just below
//                the cut, [d_b, d_c] with u_b = 2 cut - 1 (a band as wide as the removed one);
//   parallel     the whole grading shifted to smaller sizes, every size divided by dmax / d_c:
//                the prototype's sample in a smaller unit (so, for the same solid area, more
//                grains).
//
// Shapes. "Kept": each remaining grain has the elongation its size had in the prototype (the
// scaled sample loses the elongations of the removed sizes). "Redrawn": the elongations are
// drawn again so that the scaled sample has the prototype's distribution of elongation by area,
// with the same sense of correlation: the grain at area quantile p of the scaled grading takes
// the prototype's elongation at its area quantile p. For parallel gradation both are the
// prototype's shapes, so it has one variant.
//
// Each scaled run is a RunParams in its own unit (its mean size d_bar' = 1, as every run), with
// the prototype's seed, materials, loading and solver; its particle count holds the prototype's
// solid area, N' = N <A> / (<A'> f^2) with f = d_bar' / d_bar, rounded, and at least what its
// span needs (sample_scale). A case is CUSTOM where the shapes follow a table.
#pragma once

#include <string>
#include <vector>

#include "protocol/run_params.hpp"

namespace granular {

// How many scaled samples a prototype has, and the cut a scaling study takes by default.
inline constexpr int kScaledSamples = 5;
inline constexpr double kDefaultScalingCut = 0.75;

enum class ScalingMethod : unsigned char { Scalping, Replacement, Parallel };
enum class ScaledShapes : unsigned char { Kept, Redrawn };

// "scalping", "replacement", "parallel"; "kept", "redrawn".
const char* to_string(ScalingMethod m);
const char* to_string(ScaledShapes s);

struct ScaledSample {
  ScalingMethod method = ScalingMethod::Scalping;
  ScaledShapes shapes = ScaledShapes::Kept;
  RunParams params;
  double size_factor = 1.0;  // f: its unit of length d_bar' in the prototype's unit
  // "scalping, shapes kept", ..., "parallel gradation"
  std::string label() const;
  // "scalping-kept", ..., "parallel": the suffix of its run's name in a scaling study
  std::string key() const;
};

// The five scaled samples of `prototype` at `cut`, in the order scalping (kept, redrawn),
// replacement (kept, redrawn), parallel. Throws std::invalid_argument naming the field for a
// prototype of case CUSTOM, with a psd, at S = 0 or one that draw_grains refuses, for a cut
// outside (0.5, 1) (below 0.5 the replacement band would be the whole range), and when a scaled
// sample would need more than kMaxParticles grains.
std::vector<ScaledSample> scaled_samples(const RunParams& prototype, double cut);

}  // namespace granular
