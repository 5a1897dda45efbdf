// Narrow phase: exact contact geometry of one pair of contactors.
//
// Every particle shape is a "capsule": a straight core segment of half-length h swept by a disk
// of radius r. A disk is a capsule with h = 0; a rounded-cap rectangle (RCR) of size d and
// elongation lambda has r = d/2 and h = (lambda - 1) d / 2. Walls are infinite lines y = const.
//
// Conventions shared by every function here:
//  - The normal points from A to B; for wall pairs A is the particle and B the wall.
//  - The gap is the signed distance between the two surfaces along the normal (negative when
//    they overlap); a point is reported only when gap < alert.
//  - The contact point lies half-way between the two surface points.
//  - B's centre is already the minimum image of B relative to A (the caller shifts it across
//    the periodic boundary), so these functions know nothing of periodicity.
//  - `feature` gives a contact point a stable identity within its pair across steps:
//      0   single point of a pair (disk-disk, disk-RCR, disk-wall, RCR-RCR single point);
//      1,2 RCR-wall: the point at the core end at -axis (1) or +axis (2);
//          RCR-RCR two-point contact: the end of the shared overlap nearer A's -axis end (1)
//          or its +axis end (2).
//
// Two-point rule: two RCRs whose cores, projected on A's axis, overlap over a length greater
// than kTwoPointMinOverlap * min(rA, rB), and whose cores are near-parallel
// (|sin angle| <= kParallelSin), get one point at each end of the overlap, each with its own
// gap and normal, provided both gaps are below alert; otherwise one point at the closest pair
// of core points. An RCR near a wall gets a point at each core end whose gap is below alert.
#pragma once

#include <cstdint>

#include "geometry/vec2.hpp"

namespace granular {

// A capsule in world coordinates: centre, unit axis, half core length, radius.
struct Capsule {
  Vec2 centre;
  Vec2 axis;  // unit vector along the core; any unit vector for a disk
  double half_length;
  double radius;
};

// An infinite wall y = level. side = +1: the particles are above it (a bottom wall, its
// surface normal is +y); side = -1: the particles are below it (a top wall).
struct WallLine {
  double level;
  int side;
};

struct ContactPoint {
  Vec2 point;
  Vec2 normal;  // unit, from A to B
  double gap;
  std::uint8_t feature;
};

inline constexpr double kParallelSin = 1e-2;
inline constexpr double kTwoPointMinOverlap = 1e-3;

// Each returns the number of points written to out (0, 1 or 2).
int collide_disk_disk(const Capsule& a, const Capsule& b, double alert, ContactPoint out[2]);
int collide_disk_rcr(const Capsule& a, const Capsule& b, double alert, ContactPoint out[2]);
int collide_rcr_rcr(const Capsule& a, const Capsule& b, double alert, ContactPoint out[2]);
int collide_disk_wall(const Capsule& a, const WallLine& w, double alert, ContactPoint out[2]);
int collide_rcr_wall(const Capsule& a, const WallLine& w, double alert, ContactPoint out[2]);

}  // namespace granular
