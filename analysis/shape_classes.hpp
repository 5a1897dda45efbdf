// Shape classes of lambda and the stress carried by each (docs/analysis.md, "Shape classes").
//
// Classes are intervals of lambda of one width w from 1: [1, 1+w), [1+w, 1+2w), ..., the last
// one closed at the top so the largest lambda of the study (lambda_max = 5 with w = 1: [4, 5])
// is in the last class, as in the paper's figures.
//
// The stress of class i is the particle-based stress of its grains:
//   sigma^(i) = (1/V) sum_{p in i} M_p,  M_p = - sum_{c in p} f^{c->p} (x) (x_c - x_p)
// (the paper: "the granular stress tensor, taking into account only the grains belonging to a
// class"). A grain-grain contact thus gives each grain the part of f (x) l from its own centre
// to the contact point, a wall contact and a glued grain's virtual contact go whole to the
// grain's class, and sum_i sigma^(i) = sigma. p_i = tr(sigma^(i))/2 and
//   q_i = 1/2 (s'_11 - s'_22) of sigma^(i) in the principal frame of the TOTAL sigma,
// linear in sigma^(i), so sum_i q_i = q and sum_i p_i = p to round-off and q/p = (1/p) sum q_i.
#pragma once

#include <vector>

#include "analysis/frame.hpp"
#include "analysis/frame_stress.hpp"

namespace granular {

struct ShapeClassBins {
  double width = 1.0;
  int count = 1;

  // The class of a grain of elongation `lambda` (>= 1); lambdas above the top edge go to the
  // last class.
  int of(double lambda) const {
    const int k = static_cast<int>((lambda - 1.0) / width);
    return k < 0 ? 0 : (k >= count ? count - 1 : k);
  }
  double low(int k) const { return 1.0 + width * k; }
  double high(int k) const { return 1.0 + width * (k + 1); }
};

// Classes of width `width` up to `top` (0: up to the largest lambda of the frames), at least
// one. Throws std::invalid_argument for a width that is not finite and > 0, or a top below 1.
ShapeClassBins shape_class_bins(double width, double top, double largest_lambda);

struct ClassStress {
  Tensor2 sigma;            // sigma^(i) (already divided by V)
  double p = 0.0, q = 0.0;  // along the total's principal frame: they add up to p, q
  double q_own = 0.0;       // the class tensor's own deviator (its own principal frame)
};

// The class stresses from the grain moments (grain_moments), V and the total stress (whose
// principal frame measures q_i). `out` has bins.count entries.
void class_stresses(const Frame& frame, const ShapeClassBins& bins,
                    const std::vector<Tensor2>& moments, const StressState& total,
                    std::vector<ClassStress>& out);

}  // namespace granular
