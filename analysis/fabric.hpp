// The branch frame, the angular distributions of branches, forces and branch lengths, and their
// second-order Fourier fits (docs/analysis.md, "Fabric and anisotropies"; the paper's section 5).
//
// Branches: the active grain-grain contact pairs (contact_network.hpp). A branch joins two
// centres, so a two-point contact is one branch carrying the resultant of its points' forces;
// wall contacts and glue bonds have no second centre and are left out (the paper's "branches
// linked to two grains").
//
// Branch frame: n' = l/|l| turned so that n'_y >= 0 (n' = (1, 0) when n'_y = 0), with the force
// turned with it (the force on the grain n' points to, so f'_n > 0 in compression);
// t' = n' turned 90 degrees counter-clockwise; theta = acos(n'_x) in [0, pi);
// f'_n = f . n', f'_t = f . t' (unchanged by the turn: f and t' both change sign).
//
// Fourier forms on [0, pi) (the paper's, with P_B normalised on the half circle it lives on):
//   P_B(theta)   = (1/pi) [1 + a_B cos 2(theta - theta_B)]
//   <f'_n>(theta) = <f> [1 + a_fn cos 2(theta - theta_fn)]
//   <f'_t>(theta) = - <f> a_ft sin 2(theta - theta_ft)
//   <l>(theta)    = <l> [1 + a_l cos 2(theta - theta_l)]
// With t' counter-clockwise and this sign, each anisotropy adds to q when its direction is the
// major principal direction of the stress: q/p ~ (a_B + a_fn + a_ft + a_l)/2.
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

#include "analysis/contact_network.hpp"
#include "analysis/frame.hpp"

namespace granular {

// How the Fourier forms are fitted.
//  - Moments (the default): exact sums over the branches, e.g. for P_B the fabric tensor
//    <n' (x) n'>, for f'_n the force-weighted one <f'_n n' (x) n'>, solved exactly for the
//    parameters of the second-order forms (docs/analysis.md). No bins, so no bin bias and no
//    empty bins.
//  - LeastSquares: the paper's "simple fitting" of the forms to the binned distributions
//    (unweighted least squares over the bins that hold a branch).
enum class FitMethod : unsigned char { Moments, LeastSquares };
const char* to_string(FitMethod m);  // "moments", "least_squares"
// Throws std::invalid_argument naming the text.
FitMethod fit_method_from_string(std::string_view text);

struct FourierFit {
  double mean = 0.0;   // 1/pi for P_B, <f> for f'_n and f'_t, <l> for l
  double a = 0.0;      // anisotropy (>= 0)
  double theta = 0.0;  // preferred direction, radians in [0, pi)
  // mean (1 + a cos 2(t - theta)).
  double cosine_form(double t) const;
  // -mean a sin 2(t - theta) (the f'_t form).
  double sine_form(double t) const;
};

struct Anisotropies {
  FourierFit branch, radial_force, orthoradial_force, length;
  // The paper's predictions of q/p: Rothenburg and Bathurst's sum (aligned directions)
  // 1/2 (a_B + a_fn + a_ft + a_l), and the general one 1/2 sqrt(a_B^2 + a_fn^2 + a_ft^2 + a_l^2).
  double q_over_p_sum() const;
  double q_over_p_root() const;
};

// Distributions on `bins` equal bins of [0, pi), bin k centred on (k + 1/2) pi / bins.
// Conditional means of a bin without any branch are NaN (undefined, not zero).
struct AngularDistributions {
  int bins = 0;
  std::vector<double> count;              // branches per bin (summed over a window's frames)
  std::vector<double> probability;        // P_B: density, sum_k P_k (pi / bins) = 1
  std::vector<double> radial_force;       // <f'_n>(theta)
  std::vector<double> orthoradial_force;  // <f'_t>(theta)
  std::vector<double> length;             // <l>(theta)
  double bin_width() const;
  double centre(int k) const;
};

// Sums over branches from which both the distributions and the fits follow; frames of a window
// are pooled by adding them to one accumulator.
class FabricAccumulator {
 public:
  // Throws std::invalid_argument for a bin count below 1 (a fit needs at least 3 bins to be
  // determined by least squares; fewer give NaN fits by that method).
  explicit FabricAccumulator(int bins);

  // The active grain-grain pairs of `network`. Throws std::invalid_argument naming the contact
  // of a branch of zero length (it has no direction).
  void add(const Frame& frame, const ContactNetwork& network);
  // One branch: l from the centre of a to that of b, f the force on b.
  void add_branch(const Vec2& l, const Vec2& f);
  void clear();

  int bins() const { return bins_; }
  double branches() const { return n_; }
  AngularDistributions distributions() const;
  Anisotropies fit(FitMethod method) const;

 private:
  Anisotropies fit_moments() const;
  Anisotropies fit_least_squares() const;
  int bins_;
  double width_;
  std::vector<double> bin_n_, bin_fn_, bin_ft_, bin_l_;
  double n_ = 0.0, fn_ = 0.0, l_ = 0.0;
  // Sums of cos 2 theta and sin 2 theta, plain and weighted by f'_n, f'_t and l.
  double c_ = 0.0, s_ = 0.0, fn_c_ = 0.0, fn_s_ = 0.0, ft_c_ = 0.0, ft_s_ = 0.0, l_c_ = 0.0,
         l_s_ = 0.0;
};

// Least-squares fit of y_k = c0 + c1 cos 2 t_k + c2 sin 2 t_k over the points with finite y
// (NaN coefficients when fewer than 3 points or the system is singular). Exposed for tests.
struct HarmonicFit {
  double c0 = 0.0, c1 = 0.0, c2 = 0.0;
};
HarmonicFit fit_second_harmonic(const std::vector<double>& t, const std::vector<double>& y);

// The direction in [0, pi) of the doubled-angle vector (c, s) = (cos 2t, sin 2t) scaled
// (0 for a zero vector).
double axial_angle(double c, double s);

}  // namespace granular
