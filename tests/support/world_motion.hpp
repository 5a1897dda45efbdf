// The state a step changes, as bytes: positions, velocities, angles and angular velocities of
// every body, for bit-for-bit comparisons of two runs (a snapshot also holds the run's timings,
// which differ between runs).
#pragma once

#include <string>

#include "engine/world.hpp"

namespace granular::testing {

inline std::string motion_bytes(const World& w) {
  const BodyTable& b = w.bodies();
  std::string out;
  auto add = [&](const auto& v) {
    out.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(v[0]));
  };
  add(b.position);
  add(b.velocity);
  add(b.angle);
  add(b.angular_velocity);
  return out;
}

}  // namespace granular::testing
