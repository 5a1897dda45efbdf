// Angular distributions and their second-order Fourier fits on synthetic branch sets with
// known answers (analysis/fabric.hpp). Tolerances follow from the sample size: a single sample is
// held to the Rayleigh quantile of its estimator's noise, a set of replicates to a t-test, a
// deterministic (stratified) set to quadrature round-off or the bins' documented bias.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "analysis/fabric.hpp"
#include "tests/support/refusal.hpp"

namespace granular {
namespace {

constexpr double kPi = std::numbers::pi;

// The smallest difference between two axial directions (period pi).
double axial_diff(double a, double b) {
  double d = std::fmod(a - b, kPi);
  if (d > 0.5 * kPi) d -= kPi;
  if (d < -0.5 * kPi) d += kPi;
  return std::abs(d);
}

// The model of a branch set: the four second-order forms.
struct Model {
  double a_b = 0.0, theta_b = 0.0;
  double f = 1.0, a_fn = 0.0, theta_fn = 0.0;
  double a_ft = 0.0, theta_ft = 0.0;
  double l = 1.0, a_l = 0.0, theta_l = 0.0;
  double fn(double t) const { return f * (1.0 + a_fn * std::cos(2.0 * (t - theta_fn))); }
  double ft(double t) const { return -f * a_ft * std::sin(2.0 * (t - theta_ft)); }
  double len(double t) const { return l * (1.0 + a_l * std::cos(2.0 * (t - theta_l))); }
};

// One branch at angle t in [0, pi), given either way round: reversing a branch (a and b swapped)
// reverses the force on "b" too, and must change nothing.
void add(FabricAccumulator& acc, double t, double fn, double ft, double len, bool reverse) {
  const Vec2 n(std::cos(t), std::sin(t));
  Vec2 l = len * n, f = fn * n + ft * perp(n);
  if (reverse) {
    l = -l;
    f = -f;
  }
  acc.add_branch(l, f);
}

double draw_angle(std::mt19937_64& rng, double a, double theta0) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (;;) {  // rejection from the uniform density
    const double t = kPi * u(rng);
    if (u(rng) * (1.0 + a) <= 1.0 + a * std::cos(2.0 * (t - theta0))) return t;
  }
}

// Noisy branches: exponential normal forces with the model's mean at each angle, Gaussian
// tangential noise, lengths uniform within +-30 % of the model's.
void add_noisy(FabricAccumulator& acc, const Model& m, int n, std::mt19937_64& rng,
               double ft_noise) {
  std::exponential_distribution<double> expo(1.0);
  std::normal_distribution<double> gauss(0.0, ft_noise);
  std::uniform_real_distribution<double> u(0.7, 1.3);
  std::bernoulli_distribution flip(0.5);
  for (int i = 0; i < n; ++i) {
    const double t = draw_angle(rng, m.a_b, m.theta_b);
    add(acc, t, m.fn(t) * expo(rng), m.ft(t) + gauss(rng), m.len(t) * u(rng), flip(rng));
  }
}

// The Rayleigh quantile: a 2D estimator whose components each have variance at most sigma^2
// exceeds r in magnitude with probability exp(-r^2 / (2 sigma^2)); here 1e-6.
double rayleigh_bound(double sigma) {
  return sigma * std::sqrt(2.0 * std::log(1e6));
}

TEST(AnalysisFabric, IsotropicBranchesHaveNoAnisotropy) {
  std::mt19937_64 rng(11);
  const int n = 200000;
  FabricAccumulator acc(36);
  Model m;  // isotropic everything, <f> = 1, <l> = 1
  const double ft_noise = 0.3;
  add_noisy(acc, m, n, rng, ft_noise);
  ASSERT_EQ(acc.branches(), n);
  // Noise of each estimator's components (isotropic case, leading order, either method):
  // a_B: Var(2 cos 2 theta) / N = 2 / N; a_fn: 2 CV(f)^2 / N with CV = 1 (exponential);
  // a_ft: 2 E[f_t^2] / (<f>^2 N); a_l: 2 CV(l)^2 / N, CV = 0.6 / sqrt(12) (uniform +-30 %).
  const double s_b = std::sqrt(2.0 / n), s_fn = std::sqrt(2.0 / n);
  const double s_ft = std::sqrt(2.0 * ft_noise * ft_noise / n);
  const double s_l = std::sqrt(2.0 * (0.36 / 12.0) / n);
  for (FitMethod method : {FitMethod::Moments, FitMethod::LeastSquares}) {
    SCOPED_TRACE(to_string(method));
    const Anisotropies a = acc.fit(method);
    EXPECT_LT(a.branch.a, rayleigh_bound(s_b));
    EXPECT_LT(a.radial_force.a, rayleigh_bound(s_fn));
    EXPECT_LT(a.orthoradial_force.a, rayleigh_bound(s_ft));
    EXPECT_LT(a.length.a, rayleigh_bound(s_l));
    EXPECT_NEAR(a.branch.mean, 1.0 / kPi, 1e-12);
    // Means: standard errors 1/sqrt(N) (exponential) and 0.17/sqrt(N), at 5 sigma.
    EXPECT_NEAR(a.radial_force.mean, 1.0, 5.0 / std::sqrt(n));
    EXPECT_NEAR(a.length.mean, 1.0, 5.0 * 0.18 / std::sqrt(n));
  }
  // The density integrates to 1.
  const AngularDistributions d = acc.distributions();
  double integral = 0.0;
  for (double p : d.probability)
    integral += p * d.bin_width();
  EXPECT_NEAR(integral, 1.0, 1e-12);
}

// Replicates of a noisy anisotropic set: the mean estimate over R replicates must be within
// 5 standard errors of the truth, the standard error measured from the replicates themselves
// (a t-test: |t| > 5 has probability ~1e-5 at R - 1 = 39 degrees of freedom).
TEST(AnalysisFabric, KnownAnisotropiesAreRecoveredByBothMethods) {
  Model m;
  m.a_b = 0.4;
  m.theta_b = 2.3;  // ~132 degrees, the paper's typical theta_B
  m.f = 1.0;
  m.a_fn = 0.5;
  m.theta_fn = 2.1;
  m.a_ft = 0.3;
  m.theta_ft = 2.5;
  m.l = 1.0;
  m.a_l = 0.2;
  m.theta_l = 0.6;  // roughly theta_B - pi/2, as in ordered packings
  const int replicates = 40, n = 20000;
  std::mt19937_64 rng(5);
  struct Stat {
    double sum = 0.0, sum2 = 0.0;
    void add(double x) {
      sum += x;
      sum2 += x * x;
    }
  };
  // [method][quantity]: a_B, theta_B, a_fn, theta_fn, a_ft, theta_ft, a_l, theta_l, <f>, <l>.
  Stat stats[2][10];
  for (int r = 0; r < replicates; ++r) {
    FabricAccumulator acc(36);
    add_noisy(acc, m, n, rng, 0.2);
    for (int method = 0; method < 2; ++method) {
      const Anisotropies a = acc.fit(method == 0 ? FitMethod::Moments : FitMethod::LeastSquares);
      // Directions as signed differences to the truth (no wrap for these values).
      const double v[10] = {a.branch.a,
                            a.branch.theta - m.theta_b,
                            a.radial_force.a,
                            a.radial_force.theta - m.theta_fn,
                            a.orthoradial_force.a,
                            a.orthoradial_force.theta - m.theta_ft,
                            a.length.a,
                            a.length.theta - m.theta_l,
                            a.radial_force.mean,
                            a.length.mean};
      for (int q = 0; q < 10; ++q)
        stats[method][q].add(v[q]);
    }
  }
  const double truth[10] = {m.a_b, 0.0, m.a_fn, 0.0, m.a_ft, 0.0, m.a_l, 0.0, m.f, m.l};
  const char* names[10] = {"a_B",      "theta_B", "a_fn",    "theta_fn", "a_ft",
                           "theta_ft", "a_l",     "theta_l", "<f>",      "<l>"};
  // The bins add a deterministic bias of about a (pi/bins)^2 / 6 to the least-squares
  // anisotropies (docs/analysis.md), negligible here against the noise; it is allowed for.
  const double bin_bias = (kPi / 36) * (kPi / 36) / 6.0;
  for (int method = 0; method < 2; ++method) {
    for (int q = 0; q < 10; ++q) {
      SCOPED_TRACE(std::string(method == 0 ? "moments " : "least squares ") + names[q]);
      const double mean = stats[method][q].sum / replicates;
      const double var = (stats[method][q].sum2 - replicates * mean * mean) / (replicates - 1.0);
      const double se = std::sqrt(std::max(var, 0.0) / replicates);
      const double bias = method == 1 ? bin_bias * std::abs(truth[q]) : 0.0;
      EXPECT_NEAR(mean, truth[q], 5.0 * se + bias);
      EXPECT_GT(se, 0.0);
      // And the noise itself scales as 1/sqrt(N): well under 0.03 at N = 20000.
      EXPECT_LT(std::sqrt(var), 0.03);
    }
  }
}

// theta(u) for u in [0, 1): the inverse of the cumulative distribution of
// (1/pi)(1 + a cos 2(t - t0)) on [0, pi), by Newton's method.
double inverse_cdf(double u, double a, double t0) {
  auto cdf = [&](double t) {
    return (t + 0.5 * a * (std::sin(2.0 * (t - t0)) + std::sin(2.0 * t0))) / kPi;
  };
  double t = kPi * u;
  for (int i = 0; i < 60; ++i) {
    const double step = (cdf(t) - u) / ((1.0 + a * std::cos(2.0 * (t - t0))) / kPi);
    t -= step;
    if (std::abs(step) < 1e-15) break;
  }
  return t;
}

// A stratified (deterministic) set: branch c at theta(u_c), u_c = (c + 1/2)/N, with exactly the
// model's forces and lengths. Sums over it are midpoint rules of smooth periodic integrands, so
// the moments give the model's parameters to round-off, while the bins see each form averaged
// over a bin: a bias of about a (pi/bins)^2 / 6 in each anisotropy (docs/analysis.md).
TEST(AnalysisFabric, MomentsAreExactAndBinsAgreeWithinTheirBias) {
  Model m;
  m.a_b = 0.35;
  m.theta_b = 2.4;
  m.f = 1.3;
  m.a_fn = 0.45;
  m.theta_fn = 2.0;
  m.a_ft = 0.25;
  m.theta_ft = 2.6;
  m.l = 0.9;
  m.a_l = 0.15;
  m.theta_l = 0.9;
  for (int bins : {36, 12}) {
    SCOPED_TRACE(bins);
    const int n = 20000 * bins;  // enough per bin that the counts' rounding is 5e-5
    FabricAccumulator acc(bins);
    for (int c = 0; c < n; ++c) {
      const double t = inverse_cdf((c + 0.5) / n, m.a_b, m.theta_b);
      add(acc, t, m.fn(t), m.ft(t), m.len(t), c % 3 == 0);
    }
    const Anisotropies mo = acc.fit(FitMethod::Moments);
    EXPECT_NEAR(mo.branch.a, m.a_b, 1e-9);
    EXPECT_NEAR(mo.branch.theta, m.theta_b, 1e-9);
    EXPECT_NEAR(mo.radial_force.mean, m.f, 1e-9);
    EXPECT_NEAR(mo.radial_force.a, m.a_fn, 1e-9);
    EXPECT_NEAR(mo.radial_force.theta, m.theta_fn, 1e-9);
    EXPECT_NEAR(mo.orthoradial_force.a, m.a_ft, 1e-9);
    EXPECT_NEAR(mo.orthoradial_force.theta, m.theta_ft, 1e-9);
    EXPECT_NEAR(mo.length.mean, m.l, 1e-9);
    EXPECT_NEAR(mo.length.a, m.a_l, 1e-9);
    EXPECT_NEAR(mo.length.theta, m.theta_l, 1e-9);

    const Anisotropies ls = acc.fit(FitMethod::LeastSquares);
    const double delta = kPi / bins, bias = delta * delta / 6.0;
    // P_B: the bin average of cos 2 theta is cos 2 theta_k sin(delta)/delta, exactly.
    EXPECT_NEAR(ls.branch.a, m.a_b * std::sin(delta) / delta, 2e-4);
    EXPECT_NEAR(ls.branch.theta, m.theta_b, 2e-4);
    std::printf(
        "bins %d: a_B %.6f (moments %.6f), a_fn %.6f (%.6f), a_ft %.6f (%.6f), "
        "a_l %.6f (%.6f); bound a (pi/bins)^2/6 (1 + a_B) = %.2e a\n",
        bins, ls.branch.a, mo.branch.a, ls.radial_force.a, mo.radial_force.a,
        ls.orthoradial_force.a, mo.orthoradial_force.a, ls.length.a, mo.length.a,
        bias * (1.0 + m.a_b));
    // The conditional means: the bin bias, with the weight of P_B across the bin.
    const double tol = bias * (1.0 + m.a_b);
    EXPECT_NEAR(ls.radial_force.a, m.a_fn, tol * m.a_fn + 2e-4);
    EXPECT_NEAR(ls.orthoradial_force.a, m.a_ft, tol * m.a_ft + 2e-4);
    EXPECT_NEAR(ls.length.a, m.a_l, tol * m.a_l + 2e-4);
    EXPECT_LT(axial_diff(ls.radial_force.theta, m.theta_fn), tol + 2e-4);
    EXPECT_LT(axial_diff(ls.orthoradial_force.theta, m.theta_ft), tol + 2e-4);
    EXPECT_LT(axial_diff(ls.length.theta, m.theta_l), tol + 2e-4);
    EXPECT_NEAR(ls.radial_force.mean, m.f, tol * m.f + 2e-4);
    // Both predictions of q/p follow from the fitted anisotropies.
    EXPECT_NEAR(mo.q_over_p_sum(), 0.5 * (m.a_b + m.a_fn + m.a_ft + m.a_l), 1e-9);
    EXPECT_NEAR(mo.q_over_p_root(),
                0.5 * std::sqrt(m.a_b * m.a_b + m.a_fn * m.a_fn + m.a_ft * m.a_ft + m.a_l * m.a_l),
                1e-9);
  }
}

// The branch frame: n' points up (n'_y >= 0), t' is n' turned counter-clockwise, the force is
// the one on the grain n' points to.
TEST(AnalysisFabric, BranchFrameConventions) {
  FabricAccumulator acc(4);  // bins of 45 degrees
  // A branch pointing down-left (theta' = 225 degrees) is turned to 45 degrees; the force on
  // its b grain, (-1, -1) (compression along it) plus a tangential part, turns with it.
  const Vec2 n = Vec2(-1.0, -1.0).normalized();
  acc.add_branch(2.0 * n, 3.0 * n + 0.5 * perp(n));
  const AngularDistributions d = acc.distributions();
  EXPECT_EQ(d.count[0], 0.0);
  EXPECT_EQ(d.count[1], 1.0);  // [45, 90) degrees: 45 itself, after the turn
  EXPECT_NEAR(d.radial_force[1], 3.0, 1e-12);
  // t' = perp(-n) = -perp(n) and f = -(3 n + 0.5 perp(n)): f . t' = 0.5.
  EXPECT_NEAR(d.orthoradial_force[1], 0.5, 1e-12);
  EXPECT_NEAR(d.length[1], 2.0, 1e-12);
  EXPECT_TRUE(std::isnan(d.radial_force[0]));  // an empty bin is undefined, not 0
  // A horizontal branch pointing left is turned to theta = 0.
  FabricAccumulator h(4);
  h.add_branch(Vec2(-1.0, 0.0), Vec2(-1.0, 0.0));
  EXPECT_EQ(h.distributions().count[0], 1.0);
  EXPECT_NEAR(h.distributions().radial_force[0], 1.0, 1e-15);
}

TEST(AnalysisFabric, EmptySetsAndRefusals) {
  FabricAccumulator acc(36);
  const Anisotropies a = acc.fit(FitMethod::Moments);
  EXPECT_EQ(a.branch.a, 0.0);
  EXPECT_EQ(a.radial_force.mean, 0.0);
  EXPECT_EQ(acc.fit(FitMethod::LeastSquares).radial_force.a, 0.0);
  // Too few filled bins for a least-squares fit of 3 coefficients: not determined.
  FabricAccumulator two(36);
  two.add_branch(Vec2(1.0, 0.1), Vec2(1.0, 0.1));
  two.add_branch(Vec2(0.1, 1.0), Vec2(0.1, 1.0));
  EXPECT_TRUE(std::isnan(two.fit(FitMethod::LeastSquares).radial_force.a));
  EXPECT_TRUE(std::isfinite(two.fit(FitMethod::Moments).radial_force.a));
  EXPECT_NE(testing::refusal([] { FabricAccumulator bad(0); }).find("bin count 0"),
            std::string::npos);
  EXPECT_NE(testing::refusal([] { fit_method_from_string("median"); }).find("median"),
            std::string::npos);
  EXPECT_EQ(fit_method_from_string("least_squares"), FitMethod::LeastSquares);
}

TEST(AnalysisFabric, AxialAngle) {
  EXPECT_NEAR(axial_angle(std::cos(2.0 * 2.9), std::sin(2.0 * 2.9)), 2.9, 1e-12);
  // Just below 0 (= pi): a direction in [0, pi), never negative or pi itself.
  EXPECT_LT(axial_diff(axial_angle(1.0, -1e-18), 0.0), 1e-12);
  EXPECT_GE(axial_angle(1.0, -1e-18), 0.0);
  EXPECT_LT(axial_angle(1.0, -1e-18), kPi);
  EXPECT_EQ(axial_angle(0.0, 0.0), 0.0);
}

}  // namespace
}  // namespace granular
