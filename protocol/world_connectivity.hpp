// Force-bearing contacts, floating grains and the coordination number of a World, with the
// definitions of the analysis library (analysis/contact_network.hpp, docs/analysis.md): a contact
// pair (the points of a two-point contact counting once) is active when its normal force is
// > 0; a grain is floating with fewer than two active contacts, walls and the glue bond of a
// grain glued to a wall (its load passed to the wall) included; Z = 2 Nc / Np*, with Np* the
// grains that are not floating and Nc the active grain-grain pairs between two of them; c0 is
// the floating fraction of all grains.
#pragma once

#include <vector>

#include "engine/world.hpp"

namespace granular {

struct Connectivity {
  int grains = 0;
  int floating = 0;
  int active_pairs = 0;       // Nc
  double coordination = 0.0;  // Z
  double floating_fraction() const { return grains > 0 ? double(floating) / grains : 0.0; }
};

// The world must have exactly one bottom and one top wall, as the study's samples do
// (capture_frame); throws std::invalid_argument otherwise.
Connectivity connectivity(const World& world, const std::vector<ContactRecord>& contacts);

}  // namespace granular
