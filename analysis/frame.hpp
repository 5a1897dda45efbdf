// One stored state of a sample: the grains, the walls, the period and the contact forces.
//
// This is the input of the microstructure analysis, of the pictures and of the archive. It
// holds plain values only, with no link to the World that produced it, so a frame read back
// from an archive years later is analysed by exactly the same code as a live one.
//
// Conventions (those of the engine, see docs/engine.md):
//  - Grains are numbered 0 .. n-1 in the order they were added to the world (walls skipped).
//  - The sample is periodic in x with period [period_origin, period_origin + period_length)
//    (period_length 0: not periodic) and lies between two wall lines y = bottom_level (grains
//    above it) and y = top_level (grains below it).
//  - A contact's normal points from grain a to b (to the wall when b is a wall code); fn and ft
//    are the force on b along the normal and along perp(normal) = (-n_y, n_x); a takes the
//    opposite. branch is centre(b) - centre(a) with the minimum image across the period, or
//    point - centre(a) for a contact with a wall line.
//  - Grains glued to a wall (the shear phase) move with it; glued says which wall.
#pragma once

#include <cstdint>
#include <vector>

#include "geometry/period.hpp"
#include "geometry/vec2.hpp"

namespace granular {

// Codes of the two walls in FrameContact::b.
inline constexpr std::int32_t kBottomWall = -1;
inline constexpr std::int32_t kTopWall = -2;

struct FrameContact {
  std::int32_t a = 0;        // grain index
  std::int32_t b = 0;        // grain index, or kBottomWall / kTopWall
  std::uint8_t feature = 0;  // which point of a two-point contact (0 or 1), as the engine's
  Vec2 point = Vec2::Zero();
  Vec2 normal = Vec2::Zero();
  double gap = 0.0;  // negative: interpenetration
  double fn = 0.0, ft = 0.0;
  Vec2 branch = Vec2::Zero();

  bool with_wall() const { return b < 0; }
  Vec2 force() const { return fn * normal + ft * perp(normal); }
};

struct Frame {
  std::int64_t step = 0;
  double time = 0.0;
  double strain = 0.0;

  double period_origin = 0.0;
  double period_length = 0.0;
  double bottom_level = 0.0;
  double top_level = 0.0;

  // Grains, one entry per grain in every vector (structure of arrays).
  std::vector<Vec2> position;    // centre; x wrapped into the period
  std::vector<double> angle;     // of the core axis (radians); any value for a disk
  std::vector<double> diameter;  // d: the width of the grain (the disk's diameter)
  std::vector<double> lambda;    // elongation: length / width, 1 for a disk
  std::vector<Vec2> velocity;
  std::vector<double> angular_velocity;
  std::vector<std::int8_t> glued;  // 0 free, -1 glued to the bottom wall, +1 to the top wall

  // In the engine's order: the points of one pair are adjacent.
  std::vector<FrameContact> contacts;

  std::size_t grains() const { return position.size(); }
  double height() const { return top_level - bottom_level; }
  Period period() const { return {period_origin, period_length}; }
  // The volume (area) of the stress average: the box between the wall lines.
  double volume() const { return period_length * height(); }
  // Half the core length (lambda - 1) d / 2 and the cap radius d / 2 of grain i.
  double half_length(std::size_t i) const { return 0.5 * (lambda[i] - 1.0) * diameter[i]; }
  double radius(std::size_t i) const { return 0.5 * diameter[i]; }
  // Throws std::invalid_argument naming the first inconsistency (vector sizes, indices,
  // non-finite values). Frames read from files are checked before any analysis.
  void validate() const;
};

}  // namespace granular
