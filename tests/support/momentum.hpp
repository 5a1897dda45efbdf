// Test helpers: total linear momentum of a world's bodies, and the scale to read its errors by.
#pragma once

#include "engine/world.hpp"

namespace granular::testing {

inline Vec2 momentum(const World& w) {
  const BodyTable& b = w.bodies();
  Vec2 p = Vec2::Zero();
  for (BodyId i = 0; i < b.size(); ++i)
    p += b.mass[i] * b.velocity[i];
  return p;
}

// Sum of |m v|: the scale against which momentum errors are read.
inline double momentum_scale(const World& w) {
  const BodyTable& b = w.bodies();
  double s = 0.0;
  for (BodyId i = 0; i < b.size(); ++i)
    s += b.mass[i] * b.velocity[i].norm();
  return s;
}

}  // namespace granular::testing
