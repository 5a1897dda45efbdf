// The engine's data model: rigid bodies (3 degrees of freedom each) and the contactors they
// carry, as flat arrays indexed by body id and contactor id.
//
// A body usually carries one contactor (a grain, or a wall). A composite body carries several
// at fixed offsets in its frame: a wall with the grains glued to it moves as one rigid body.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "geometry/shape.hpp"
#include "geometry/vec2.hpp"

namespace granular {

using BodyId = std::uint32_t;
using ContactorId = std::uint32_t;

enum Axis : int { kX = 0, kY = 1, kRot = 2 };

// How a degree of freedom moves. A free one follows the equations of motion under contact
// reactions, gravity and its applied force; an imposed one moves at its imposed velocity
// whatever the reactions (as if it had infinite inertia on that axis).
enum class DofMode : unsigned char { Free, Imposed };

struct BodyTable {
  std::vector<Vec2> position;  // centre of mass
  std::vector<double> angle;
  std::vector<Vec2> velocity;
  std::vector<double> angular_velocity;
  std::vector<double> mass;
  std::vector<double> inertia;  // polar moment about the centre of mass
  std::vector<std::array<DofMode, 3>> mode;
  std::vector<std::array<double, 3>> imposed;  // imposed velocity per axis (when Imposed)
  std::vector<std::array<double, 3>> force;    // applied force / torque per axis (when Free)
  std::vector<std::uint8_t> has_wall;          // carries a wall contactor
  std::vector<std::uint8_t> absorbed;          // glued into another body; carries nothing

  std::size_t size() const { return position.size(); }
  bool movable(BodyId b) const {
    const auto& m = mode[b];
    return m[0] == DofMode::Free || m[1] == DofMode::Free || m[2] == DofMode::Free;
  }
};

struct ContactorTable {
  // Static description, in the frame of the carrying body.
  std::vector<ShapeKind> kind;
  std::vector<double> radius;       // d/2 for disks and RCRs
  std::vector<double> half_length;  // half core length (lambda - 1) d / 2; 0 for disks
  std::vector<Vec2> offset;         // from the body's centre of mass, body frame
  std::vector<double> angle_offset;
  std::vector<int> material;
  std::vector<int> wall_side;  // walls: +1 grains above, -1 grains below
  std::vector<BodyId> body;    // carrying body
  std::vector<BodyId> origin;  // the body the contactor was created with (its grain id)

  // World pose, refreshed before every detection.
  std::vector<Vec2> centre;  // x wrapped into the period when there is one
  std::vector<Vec2> axis;    // unit vector along the core
  std::vector<Vec2> lever;   // offset turned into the world frame: centre - body centre

  std::size_t size() const { return kind.size(); }
};

}  // namespace granular
