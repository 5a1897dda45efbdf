// Small 2D geometry helpers shared by the engine. Vectors are Eigen's fixed-size 2-vectors;
// the helpers add what 2D mechanics needs and Eigen does not name (scalar cross product,
// perpendicular, rotation by an angle).
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace granular {

using Vec2 = Eigen::Vector2d;

// z-component of the 3D cross product of two in-plane vectors.
inline double cross(const Vec2& a, const Vec2& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// a turned 90 degrees counter-clockwise.
inline Vec2 perp(const Vec2& a) {
  return Vec2(-a.y(), a.x());
}

// Unit vector at angle `angle` from the x axis.
inline Vec2 direction(double angle) {
  return Vec2(std::cos(angle), std::sin(angle));
}

// v rotated by the rotation whose cosine and sine are c and s.
inline Vec2 rotate(const Vec2& v, double c, double s) {
  return Vec2(c * v.x() - s * v.y(), s * v.x() + c * v.y());
}

}  // namespace granular
