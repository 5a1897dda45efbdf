// local_coulomb.hpp iterates over a braced list (`for (double s : {s0, -s0})`) but does not
// include <initializer_list> itself, so on its own it does not compile (GCC: "deducing from
// brace-enclosed initializer list requires #include <initializer_list>"). Reported; included
// here first until the header includes it.
#include <initializer_list>
// clang-format off
#include "engine/local_coulomb.hpp"
// clang-format on

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <sstream>
#include <string>

namespace granular {
namespace {

struct Block {
  double nn, nt, tt;
};

// Checks the 2D Signorini-Coulomb conditions at (rn, rt) for the block w, friction mu and free
// velocity (wfn, wft). Returns "" when they hold, else what failed. Tolerances are relative to
// the magnitudes involved: the free velocity and the velocity the impulse produces.
std::string violation(const Block& b, double mu, double wfn, double wft, double rn, double rt,
                      double rel) {
  std::ostringstream why;
  why.precision(17);
  if (!std::isfinite(rn) || !std::isfinite(rt)) {
    why << "non-finite r";
    return why.str();
  }
  const double wn = wfn + b.nn * rn + b.nt * rt;
  const double wt = wft + b.nt * rn + b.tt * rt;
  // Scale of the velocities: |wf| and the size of each term of W r.
  const double vel = std::abs(wfn) + std::abs(wft) + std::abs(b.nn * rn) + std::abs(b.nt * rt) +
                     std::abs(b.nt * rn) + std::abs(b.tt * rt);
  const double imp = std::abs(rn) + std::abs(rt);
  const double ev = rel * vel;
  if (rn < 0.0) why << "rn < 0; ";
  if (wn < -ev) why << "wn < 0 (" << wn << "); ";
  if (std::abs(rn * wn) > ev * imp) why << "rn wn != 0 (" << rn * wn << "); ";
  if (std::abs(rt) > mu * rn * (1.0 + rel) + rel * 1e-300) why << "|rt| > mu rn; ";
  const bool sliding = std::abs(rt) >= mu * rn * (1.0 - 1e3 * rel);
  if (!sliding && std::abs(wt) > ev) why << "inside the cone but wt != 0 (" << wt << "); ";
  if (sliding && rt * wt > ev * imp) why << "slip does not oppose rt (" << rt * wt << "); ";
  if (why.str().empty()) return "";
  why << " [W = " << b.nn << " " << b.nt << " " << b.tt << ", mu = " << mu << ", wf = " << wfn
      << " " << wft << ", r = " << rn << " " << rt << ", w = " << wn << " " << wt << "]";
  return why.str();
}

// SPD block with eigenvalues l1 >= l2 > 0 and principal axis at angle phi.
Block spd(double l1, double l2, double phi) {
  const double c = std::cos(phi), s = std::sin(phi);
  return {l1 * c * c + l2 * s * s, (l1 - l2) * c * s, l1 * s * s + l2 * c * c};
}

// The block two free bodies give a contact (as nlgs.cpp assembles it): inverse masses and arms.
Block from_bodies(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double ang = 2.0 * std::numbers::pi * u(rng);
  const double nx = std::cos(ang), ny = std::sin(ang), tx = -ny, ty = nx;
  Block b{0.0, 0.0, 0.0};
  for (int k = 0; k < 2; ++k) {
    const double im = 0.1 + 3.0 * u(rng), ii = (0.1 + 5.0 * u(rng)) * (u(rng) < 0.2 ? 0.0 : 1.0);
    const double px = 2.0 * u(rng) - 1.0, py = 2.0 * u(rng) - 1.0;
    const double cn = px * ny - py * nx, ct = px * ty - py * tx;
    b.nn += im * nx * nx + im * ny * ny + ii * cn * cn;
    b.nt += im * nx * tx + im * ny * ty + ii * cn * ct;
    b.tt += im * tx * tx + im * ty * ty + ii * ct * ct;
  }
  return b;
}

TEST(LocalCoulomb, RandomBlocksSatisfySignoriniCoulomb) {
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int n = 100000;
  int failures = 0, stick = 0, slide = 0, open = 0, near_singular = 0, not_invertible = 0;
  for (int i = 0; i < n; ++i) {
    Block b{};
    const double scale = std::pow(10.0, 4.0 * u(rng) - 2.0);
    const int family = i % 5;
    if (family == 0) {  // well conditioned, arbitrary axes
      b = spd(scale, scale * (0.05 + 0.95 * u(rng)), std::numbers::pi * u(rng));
    } else if (family == 1) {  // no normal-tangent coupling
      b = {scale * (0.1 + u(rng)), 0.0, scale * (0.1 + u(rng))};
    } else if (family == 2) {  // strongly coupled (|nt| near sqrt(nn tt))
      b = spd(scale, scale * std::pow(10.0, -3.0 * u(rng)), std::numbers::pi * u(rng));
    } else if (family == 3) {  // near-singular (condition number 1e4 to 1e10), still SPD
      b = spd(scale, scale * std::pow(10.0, -4.0 - 6.0 * u(rng)), std::numbers::pi * u(rng));
      ++near_singular;
    } else {
      b = from_bodies(rng);
    }
    const double mu = 1.5 * u(rng);
    const double vs = std::pow(10.0, 4.0 * u(rng) - 2.0);
    const double wfn = vs * (2.0 * u(rng) - 1.0), wft = vs * (2.0 * u(rng) - 1.0);
    const Delassus w = make_delassus(b.nn, b.nt, b.tt);
    if (!w.trusts_sticking()) ++not_invertible;
    double rn = -1.0, rt = -1.0;
    solve_coulomb(w, mu, wfn, wft, rn, rt);
    const std::string why = violation(b, mu, wfn, wft, rn, rt, 1e-10);
    if (!why.empty()) {
      if (++failures <= 10) ADD_FAILURE() << "case " << i << " (family " << family << "): " << why;
    }
    if (rn == 0.0)
      ++open;
    else if (std::abs(rt) < mu * rn * (1.0 - 1e-9))
      ++stick;
    else
      ++slide;
  }
  EXPECT_EQ(failures, 0);
  // Every branch was exercised many times.
  EXPECT_GT(open, n / 10);
  EXPECT_GT(stick, n / 20);
  EXPECT_GT(slide, n / 20);
  EXPECT_GT(near_singular, n / 10);
  // Condition numbers up to 1e10 stay above make_delassus's invertibility threshold (see
  // NonInvertibleSpdBlock below for what happens beyond it).
  EXPECT_EQ(not_invertible, 0);
}

// A body with a single free translational axis (say a wall free along y) against a body that
// cannot move: W = im (a^2, ab; ab, b^2) with (a, b) the axis' components on (n, t), exactly
// singular. A closed contact (no gap term) has its free velocity in the range of W, wf = v (a,
// b), so a solution always exists: w = 0 with any impulse of the right size inside the cone,
// or sliding when the cone allows it. The solver must find one for every inclination and mu.
TEST(LocalCoulomb, SingleAxisMobilityAgainstFixedBody) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 20000; ++i) {
    const double phi = std::numbers::pi * (u(rng) - 0.5);  // normal within 90 deg of the axis
    const double a = std::cos(phi), b = std::sin(phi), im = 0.1 + 10.0 * u(rng);
    const Block blk{im * a * a, im * a * b, im * b * b};
    const double v = -(0.01 + 3.0 * u(rng));  // approaching
    const double mu = 1.5 * u(rng);
    const Delassus w = make_delassus(blk.nn, blk.nt, blk.tt);
    ASSERT_FALSE(w.trusts_sticking()) << i;
    double rn = -1.0, rt = -1.0;
    solve_coulomb(w, mu, v * a, v * b, rn, rt);
    const std::string why = violation(blk, mu, v * a, v * b, rn, rt, 1e-10);
    ASSERT_EQ(why, "") << "case " << i;
    // Whatever the branch, the approach along the single axis is stopped: W r = -wf.
    const double tol = 1e-12 * (std::abs(v) + im * (std::abs(rn) + std::abs(rt)));
    EXPECT_NEAR(blk.nn * rn + blk.nt * rt, -v * a, tol);
    EXPECT_NEAR(blk.nt * rn + blk.tt * rt, -v * b, tol);
  }
}

// A block make_delassus declares not invertible (det <= 1e-12 Wnn Wtt) but that is still
// positive definite may have only a sticking solution: with mu |W_nt| > W_nn the sliding branch
// in one direction has a negative normal impulse, and the slip rules out the other. solve_coulomb
// then tries sticking after the sliding branches, instead of ending in the frictionless
// impulse (rt = 0 inside the cone with a slip, which violates Coulomb). In random sampling of
// blocks with det / (Wnn Wtt) < 1e-12, about 15 % of the cases need that branch.
TEST(LocalCoulomb, NonInvertibleSpdBlockWithOnlyAStickingSolution) {
  // Eigenvalues 1 and 1e-13, principal axis at 1.2 rad: det / (Wnn Wtt) ~ 9e-13.
  const double l1 = 1.0, l2 = 1e-13, phi = 1.2;
  const Block b = spd(l1, l2, phi);
  const double mu = 1.0, wfn = -0.5, wft = 0.2;
  const Delassus w = make_delassus(b.nn, b.nt, b.tt);
  ASSERT_FALSE(w.trusts_sticking());
  ASSERT_LT(w.inv_det, 0.0);  // positive definite: its sticking solution is tried last
  // The exact sticking solution, from the eigen-decomposition: r = -sum_k (e_k . wf) / l_k e_k.
  const double c = std::cos(phi), s = std::sin(phi);
  const double p1 = c * wfn + s * wft, p2 = -s * wfn + c * wft;
  const double sn = -(p1 / l1 * c - p2 / l2 * s), st = -(p1 / l1 * s + p2 / l2 * c);
  ASSERT_GT(sn, 0.0);
  ASSERT_LT(std::abs(st), mu * sn);  // inside the cone: a valid solution exists
  EXPECT_EQ(violation(b, mu, wfn, wft, sn, st, 1e-6), "");
  double rn = 0.0, rt = 0.0;
  solve_coulomb(w, mu, wfn, wft, rn, rt);
  const std::string why = violation(b, mu, wfn, wft, rn, rt, 1e-6);
  EXPECT_EQ(why, "");
}

TEST(LocalCoulomb, SeparatingGivesNoReaction) {
  for (double wft : {-2.0, 0.0, 3.0}) {
    for (double wfn : {0.0, 1e-12, 0.5, 7.0}) {
      const Delassus w = make_delassus(2.0, 0.7, 1.0);
      double rn = 9.0, rt = 9.0;
      solve_coulomb(w, 0.8, wfn, wft, rn, rt);
      EXPECT_EQ(rn, 0.0);
      EXPECT_EQ(rt, 0.0);
    }
  }
}

TEST(LocalCoulomb, StickingCaseIsMinusInverseTimesFreeVelocity) {
  // W = [[2, 0.5], [0.5, 1]], wf = (-1, 0.1): W^-1 = [[1, -0.5], [-0.5, 2]] / 1.75, so
  // r = -W^-1 wf = (0.6, -0.4), inside the cone for mu = 1 (0.4 < 0.6).
  const Delassus w = make_delassus(2.0, 0.5, 1.0);
  ASSERT_TRUE(w.trusts_sticking());
  EXPECT_NEAR(w.inv_det, 1.0 / 1.75, 1e-15);
  double sn = 0.0, st = 0.0;
  w.sticking(-1.0, 0.1, sn, st);
  EXPECT_NEAR(sn, 0.6, 1e-15);
  EXPECT_NEAR(st, -0.4, 1e-15);
  double rn = 0.0, rt = 0.0;
  solve_coulomb(w, 1.0, -1.0, 0.1, rn, rt);
  EXPECT_NEAR(rn, 0.6, 1e-15);
  EXPECT_NEAR(rt, -0.4, 1e-15);
  // Same block with a smaller mu (mu rn = 0.24 < 0.4): it slides instead, against wft > 0, so
  // rt = -mu rn and rn = -wfn / (Wnn - mu Wnt) = 1 / (2 - 0.2) = 1 / 1.8, rt = -0.4 / 1.8.
  solve_coulomb(w, 0.4, -1.0, 0.1, rn, rt);
  EXPECT_NEAR(rn, 1.0 / 1.8, 1e-15);
  EXPECT_NEAR(rt, -0.4 / 1.8, 1e-15);
  // Slip wt = 0.1 + 0.5 rn + rt = 0.1 + 0.1 / 1.8 > 0 opposes rt < 0.
  EXPECT_GT(0.1 + 0.5 * rn + 1.0 * rt, 0.0);
}

TEST(LocalCoulomb, SlidingCaseUncoupled) {
  // W = diag(2, 3), mu = 0.3, wf = (-1, 2). Sticking would need rt = -2/3, outside the cone
  // (mu rn = 0.15), so it slides against wft > 0: rn = 1/2, rt = -0.15, wt = 2 - 0.45 = 1.55.
  const Delassus w = make_delassus(2.0, 0.0, 3.0);
  double rn = 0.0, rt = 0.0;
  solve_coulomb(w, 0.3, -1.0, 2.0, rn, rt);
  EXPECT_NEAR(rn, 0.5, 1e-15);
  EXPECT_NEAR(rt, -0.15, 1e-15);
  // Mirror image: wft < 0 slides the other way.
  solve_coulomb(w, 0.3, -1.0, -2.0, rn, rt);
  EXPECT_NEAR(rn, 0.5, 1e-15);
  EXPECT_NEAR(rt, 0.15, 1e-15);
}

TEST(LocalCoulomb, SlidingCaseCoupled) {
  // A contact off the centre line of a body (W_nt != 0): W = [[1.78, -0.8], [-0.8, 1]],
  // mu = 0.5, wf = (-0.84, -0.4). Sticking: r = (1.16, 1.384) / 1.14, |rt| > mu rn. Sliding
  // with rt = +mu rn: rn = 0.84 / (1.78 - 0.5 * 0.8) = 14/23, rt = 7/23, and the slip
  // wt = -0.4 - 0.8 * 14/23 + 7/23 = -13.4/23 < 0 opposes rt.
  const Delassus w = make_delassus(1.78, -0.8, 1.0);
  double rn = 0.0, rt = 0.0;
  solve_coulomb(w, 0.5, -0.84, -0.4, rn, rt);
  EXPECT_NEAR(rn, 14.0 / 23.0, 1e-15);
  EXPECT_NEAR(rt, 7.0 / 23.0, 1e-15);
  EXPECT_NEAR(-0.4 - 0.8 * rn + rt, -13.4 / 23.0, 1e-15);
}

TEST(LocalCoulomb, FrictionlessContactOnlyPushesAlongTheNormal) {
  const Delassus w = make_delassus(2.0, 0.6, 1.5);
  double rn = 0.0, rt = 1.0;
  solve_coulomb(w, 0.0, -3.0, 0.7, rn, rt);
  EXPECT_EQ(rt, 0.0);
  EXPECT_NEAR(rn, 1.5, 1e-15);
}

TEST(LocalCoulomb, RankOneBlockSlides) {
  // A contact whose bodies can only move along the normal (e.g. a grain on a wall whose only
  // free axis is y, against a fixed body): W = [[1, 0], [0, 0]]. No sticking solution; the
  // sliding branch gives rn = -wfn / Wnn and rt = -mu rn sign(wft).
  const Delassus w = make_delassus(1.0, 0.0, 0.0);
  EXPECT_FALSE(w.trusts_sticking());
  EXPECT_EQ(w.inv_det, 0.0);
  double rn = 0.0, rt = 0.0;
  solve_coulomb(w, 0.5, -2.0, 1.0, rn, rt);
  EXPECT_NEAR(rn, 2.0, 1e-15);
  EXPECT_NEAR(rt, -1.0, 1e-15);
  EXPECT_EQ(violation({1.0, 0.0, 0.0}, 0.5, -2.0, 1.0, rn, rt, 1e-12), "");
}

}  // namespace
}  // namespace granular
