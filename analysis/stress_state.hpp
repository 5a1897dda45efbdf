// A 2D stress tensor and the invariants the study reports: p = (s1 + s2)/2 and q = (s1 - s2)/2
// from the principal stresses s1 >= s2, and the major principal direction. Compression is
// counted positive. Shared by the analysis of frames (analysis/frame_stress.hpp) and the live
// measurement of a running sample (protocol/world_stress.hpp).
#pragma once

namespace granular {

struct StressState {
  double xx = 0.0, yy = 0.0, xy = 0.0, yx = 0.0;  // sigma_ij, with compression positive
  double p = 0.0, q = 0.0;
  double major_angle = 0.0;  // direction of the major principal stress, radians in [0, pi)
  double q_over_p() const { return p != 0.0 ? q / p : 0.0; }
};

// p, q and the principal direction of a symmetric part of (xx, yy, xy, yx).
void stress_invariants(StressState& s);

}  // namespace granular
