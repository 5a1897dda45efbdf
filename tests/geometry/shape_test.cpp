#include "geometry/shape.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace granular {
namespace {

constexpr double kPi = std::numbers::pi;

// Composite Simpson rule on [a, b] with n (even) intervals.
template <typename F>
double simpson(F f, double a, double b, int n) {
  const double h = (b - a) / n;
  double s = f(a) + f(b);
  for (int i = 1; i < n; ++i)
    s += (i % 2 == 1 ? 4.0 : 2.0) * f(a + i * h);
  return s * h / 3.0;
}

// Area and polar moment about the centroid, by integrating the height profile of the shape in
// x (its axis along x, centred at the origin). The half-height is y(x) = r on the core
// |x| <= h and sqrt(r^2 - (|x| - h)^2) over the caps. A vertical strip at x contributes
//   dA = 2 y dx,   dJ = (2 y x^2 + 2 y^3 / 3) dx.
// On the caps x = h + r sin(phi), so y = r cos(phi) and dx = r cos(phi) dphi: the integrand is
// smooth and Simpson converges fast (no square-root end singularity).
struct Integrated {
  double area, polar;
};

Integrated integrate_profile(double d, double lambda) {
  const double r = 0.5 * d, h = 0.5 * (lambda - 1.0) * d;
  const int n = 2000;
  double area = 0.0, polar = 0.0;
  if (h > 0.0) {
    area += simpson([&](double) { return 2.0 * r; }, -h, h, n);
    polar += simpson([&](double x) { return 2.0 * r * x * x + 2.0 * r * r * r / 3.0; }, -h, h, n);
  }
  // One cap (x > h); the other is its mirror image.
  const double cap_area = simpson(
      [&](double phi) {
        const double y = r * std::cos(phi);
        return 2.0 * y * r * std::cos(phi);
      },
      0.0, 0.5 * kPi, n);
  const double cap_polar = simpson(
      [&](double phi) {
        const double y = r * std::cos(phi);
        const double x = h + r * std::sin(phi);
        return (2.0 * y * x * x + 2.0 * y * y * y / 3.0) * r * std::cos(phi);
      },
      0.0, 0.5 * kPi, n);
  area += 2.0 * cap_area;
  polar += 2.0 * cap_polar;
  return {area, polar};
}

bool inside(double x, double y, double r, double h) {
  const double cx = std::max(0.0, std::abs(x) - h);
  return cx * cx + y * y <= r * r;
}

TEST(Shape, AreaAndPolarMomentMatchProfileIntegration) {
  for (double lambda : {1.0, 1.5, 3.0, 5.0, 10.0}) {
    for (double d : {0.05, 0.3, 1.0, 2.5, 7.0}) {
      const Integrated ref = integrate_profile(d, lambda);
      EXPECT_NEAR(rcr_area(d, lambda), ref.area, 1e-9 * ref.area)
          << "lambda " << lambda << " d " << d;
      EXPECT_NEAR(rcr_polar_moment(d, lambda), ref.polar, 1e-9 * ref.polar)
          << "lambda " << lambda << " d " << d;
    }
  }
}

// An independent, cruder check by brute force: midpoint rule on a 2D grid over the bounding
// box (relative accuracy of a few 1e-5 with this grid).
TEST(Shape, AreaAndPolarMomentMatchGridIntegration) {
  for (double lambda : {1.0, 1.5, 3.0, 5.0, 10.0}) {
    const double d = 1.3;
    const double r = 0.5 * d, h = 0.5 * (lambda - 1.0) * d;
    const int ny = 800;
    const int nx = static_cast<int>(ny * (h + r) / r);
    const double dx = 2.0 * (h + r) / nx, dy = 2.0 * r / ny;
    double area = 0.0, polar = 0.0;
    for (int i = 0; i < nx; ++i) {
      const double x = -(h + r) + (i + 0.5) * dx;
      for (int j = 0; j < ny; ++j) {
        const double y = -r + (j + 0.5) * dy;
        if (!inside(x, y, r, h)) continue;
        area += dx * dy;
        polar += (x * x + y * y) * dx * dy;
      }
    }
    EXPECT_NEAR(rcr_area(d, lambda), area, 2e-4 * area) << "lambda " << lambda;
    EXPECT_NEAR(rcr_polar_moment(d, lambda), polar, 2e-4 * polar) << "lambda " << lambda;
  }
}

TEST(Shape, DiskIsTheLambdaOneCase) {
  for (double d : {0.1, 1.0, 3.7}) {
    EXPECT_NEAR(rcr_area(d, 1.0), kPi * d * d / 4.0, 1e-15 * d * d);
    EXPECT_NEAR(rcr_polar_moment(d, 1.0), kPi * d * d * d * d / 32.0, 1e-15 * d * d * d * d);
    const MassProperties mp = rcr_mass_properties(d, 1.0, 2.0);
    EXPECT_NEAR(mp.mass, 2.0 * kPi * d * d / 4.0, 1e-14 * d * d);
    // Disk: I = m d^2 / 8.
    EXPECT_NEAR(mp.inertia, mp.mass * d * d / 8.0, 1e-14 * mp.mass * d * d);
  }
}

TEST(Shape, RectangleLimitDominatesForLongGrains) {
  // For a long grain the caps become negligible: J -> m L^2 / 12 with L the total length.
  const double d = 1.0, lambda = 1000.0;
  const double area = rcr_area(d, lambda), polar = rcr_polar_moment(d, lambda);
  const double length = lambda * d;
  EXPECT_NEAR(polar / (area * length * length / 12.0), 1.0, 5e-3);
}

TEST(Shape, MassPropertiesScaleWithDensity) {
  for (double lambda : {1.0, 2.0, 4.5}) {
    const double d = 0.8;
    const MassProperties one = rcr_mass_properties(d, lambda, 1.0);
    EXPECT_DOUBLE_EQ(one.area, rcr_area(d, lambda));
    EXPECT_DOUBLE_EQ(one.mass, rcr_area(d, lambda));
    EXPECT_DOUBLE_EQ(one.inertia, rcr_polar_moment(d, lambda));
    for (double rho : {0.25, 2.0, 7.5}) {
      const MassProperties mp = rcr_mass_properties(d, lambda, rho);
      EXPECT_DOUBLE_EQ(mp.area, one.area);
      EXPECT_NEAR(mp.mass, rho * one.mass, 1e-15 * rho * one.mass);
      EXPECT_NEAR(mp.inertia, rho * one.inertia, 1e-15 * rho * one.inertia);
    }
  }
}

TEST(Shape, MassPropertiesScaleWithSize) {
  // Area goes as d^2 and the polar moment as d^4 at fixed lambda.
  for (double lambda : {1.0, 3.0}) {
    const double a1 = rcr_area(1.0, lambda), j1 = rcr_polar_moment(1.0, lambda);
    EXPECT_NEAR(rcr_area(3.0, lambda), 9.0 * a1, 1e-13 * a1);
    EXPECT_NEAR(rcr_polar_moment(3.0, lambda), 81.0 * j1, 1e-12 * j1);
  }
}

// Expects rcr_mass_properties to throw std::invalid_argument whose message contains `name`
// and `value_text`.
void expect_refused(double d, double lambda, double density, const std::string& name,
                    const std::string& value_text) {
  try {
    rcr_mass_properties(d, lambda, density);
    ADD_FAILURE() << "no exception for d " << d << " lambda " << lambda << " density " << density;
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(name), std::string::npos) << msg;
    EXPECT_NE(msg.find(value_text), std::string::npos) << msg;
  }
}

TEST(Shape, InvalidValuesAreRefusedByName) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  // " d " with spaces: the size is named d; the other messages must not be mistaken for it.
  expect_refused(0.0, 2.0, 1.0, " d ", "0");
  expect_refused(-1.0, 2.0, 1.0, " d ", "-1");
  expect_refused(nan, 2.0, 1.0, " d ", "nan");
  expect_refused(inf, 2.0, 1.0, " d ", "inf");
  expect_refused(1.0, 0.5, 1.0, "lambda", "0.5");
  expect_refused(1.0, 0.0, 1.0, "lambda", "0");
  expect_refused(1.0, nan, 1.0, "lambda", "nan");
  expect_refused(1.0, inf, 1.0, "lambda", "inf");
  expect_refused(1.0, 2.0, 0.0, "density", "0");
  expect_refused(1.0, 2.0, -3.0, "density", "-3");
  expect_refused(1.0, 2.0, nan, "density", "nan");
  // The size is checked first and the other messages do not name it.
  try {
    rcr_mass_properties(1.0, 0.5, 1.0);
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).find(" d "), std::string::npos) << e.what();
  }
  try {
    rcr_mass_properties(1.0, 2.0, 0.0);
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).find("lambda"), std::string::npos) << e.what();
  }
  // Boundary values are valid.
  EXPECT_NO_THROW(rcr_mass_properties(1e-6, 1.0, 1e-6));
}

TEST(Shape, ShapeKindNames) {
  EXPECT_STREQ(to_string(ShapeKind::Disk), "disk");
  EXPECT_STREQ(to_string(ShapeKind::Rcr), "rcr");
  EXPECT_STREQ(to_string(ShapeKind::Wall), "wall");
}

}  // namespace
}  // namespace granular
