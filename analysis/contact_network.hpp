// Force-bearing contacts, floating grains and coordination (docs/analysis.md, "Connectivity").
//
//  - Contact pairs: the points of one pair of contactors (the two points of parallel flat
//    sides) are one contact, with the summed normal force and the resultant force. The paper
//    counts contacts between bodies; a two-point contact is one face-to-face contact.
//  - Active: a pair whose summed normal force exceeds the threshold (default 0: fn > 0).
//  - Glue bonds: a grain glued to a wall (shear phase) has no contact with it in the frame (it
//    is part of the wall's rigid body); its virtual contact, the load it passes to the wall
//    (frame_stress.hpp), is its contact with the wall, active when that load presses it onto
//    the wall by more than the threshold.
//  - Floating: a grain with fewer than two active contacts, wall contacts and glue bonds
//    included (the paper: "bodies having less than two active contacts"; a wall is a body).
//    c0 = floating / all grains.
//  - Z = 2 Nc / Np*: Np* the grains that are not floating, Nc the active grain-grain contacts
//    between two of them (the paper's force-bearing contacts between grains transmitting
//    forces; walls are not grains). Per grain, z_i = its active grain-grain contacts with
//    grains that are not floating, so sum_i z_i = 2 Nc over the non-floating grains.
//  - Per shape class: Z_lambda = mean z_i over the class's non-floating grains (so that
//    sum_lambda Np*_lambda Z_lambda = Np* Z), c0_lambda = floating / grains of the class.
#pragma once

#include <cstdint>
#include <vector>

#include "analysis/frame.hpp"
#include "analysis/frame_stress.hpp"
#include "analysis/shape_classes.hpp"

namespace granular {

struct NetworkOptions {
  double force_threshold = 0.0;  // a contact is active when its normal force is above this
  // Throws std::invalid_argument when the threshold is negative or not finite.
  void validate() const;
};

struct ContactPair {
  std::int32_t a = 0, b = 0;  // as FrameContact (b < 0: a wall)
  std::int32_t first = 0;     // index of its first point in Frame::contacts
  std::int32_t points = 1;    // 1 or 2
  double fn = 0.0;            // sum of its points' normal forces
  Vec2 force = Vec2::Zero();  // resultant force on b
  bool active = false;
  bool with_wall() const { return b < 0; }
};

struct ContactNetwork {
  std::vector<ContactPair> pairs;  // grain-grain and grain-wall, in frame order
  std::vector<VirtualContact> virtuals;
  std::vector<std::int32_t> active;    // per grain: its active contacts, walls and glue included
  std::vector<std::int32_t> z;         // per grain: z_i (0 for a floating grain)
  std::vector<std::uint8_t> floating;  // per grain
  int grains = 0;
  int floating_grains = 0;
  int active_points = 0;         // contact points with fn > threshold (diagnostic)
  int active_branches = 0;       // active grain-grain pairs (the fabric's branches)
  int active_wall_contacts = 0;  // active grain-wall pairs and glue bonds
  int carrying_pairs = 0;        // Nc
  double coordination = 0.0;     // Z (0 when every grain floats)
  double floating_fraction() const { return grains > 0 ? double(floating_grains) / grains : 0.0; }

  std::vector<Vec2> scratch;  // reused by build_contact_network
};

// Builds the network of `frame` into `out`, reusing its storage. The points of one pair must be
// adjacent in frame.contacts (the Frame convention).
void build_contact_network(const Frame& frame, const NetworkOptions& options, ContactNetwork& out);

struct ClassConnectivity {
  int grains = 0, floating = 0;
  double coordination = 0.0;       // Z_lambda (0 when no grain of the class carries force)
  double floating_fraction = 0.0;  // c0_lambda
};

void class_connectivity(const Frame& frame, const ContactNetwork& network,
                        const ShapeClassBins& bins, std::vector<ClassConnectivity>& out);

}  // namespace granular
