// Particle shapes and their exact mass properties.
//
// A disk of diameter d, and a rounded-cap rectangle (RCR, a 2D "stadium") of size d (the
// inscribed-circle diameter, i.e. its width) and elongation lambda = total length / d: a
// rectangle (lambda - 1) d long and d wide capped by two half-disks of diameter d.
#pragma once

namespace granular {

enum class ShapeKind : unsigned char { Disk = 0, Rcr = 1, Wall = 2 };

const char* to_string(ShapeKind kind);

struct MassProperties {
  double area;     // 2D volume
  double mass;     // area * density
  double inertia;  // polar moment about the centroid
};

// Area of an RCR: pi d^2 / 4 + (lambda - 1) d^2 (a disk for lambda = 1).
double rcr_area(double d, double lambda);

// Polar moment of area of an RCR about its centroid, per unit density:
// with r = d/2 and core length a = (lambda - 1) d,
//   J = a d (a^2 + d^2) / 12                       (the rectangle)
//     + pi r^4 / 2 + pi r^2 a^2 / 4 + 4 a r^3 / 3   (the two caps, by the parallel-axis rule)
double rcr_polar_moment(double d, double lambda);

// Mass properties of a disk (lambda = 1) or an RCR of size d and elongation lambda.
// Throws std::invalid_argument naming the bad value when d <= 0, lambda < 1 or density <= 0.
MassProperties rcr_mass_properties(double d, double lambda, double density);

}  // namespace granular
