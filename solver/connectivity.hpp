// Force-bearing contacts, floating grains and the coordination number.
//
// A contact is active when it carries a normal force (fn > 0). Grains are the non-wall
// contactors. A grain is floating when it has fewer than two active contacts (with grains or
// walls, a two-point contact of one pair counting once). Z = 2 Nc / Np*, with Np* the grains
// that are not floating and Nc the active grain-grain pairs between two of them; c0 is the
// floating fraction of all grains.
#pragma once

#include <vector>

#include "solver/world.hpp"

namespace granular {

struct Connectivity {
  int grains = 0;
  int floating = 0;
  int active_pairs = 0;       // Nc
  double coordination = 0.0;  // Z
  double floating_fraction() const { return grains > 0 ? double(floating) / grains : 0.0; }
};

Connectivity connectivity(const World& world, const std::vector<ContactRecord>& contacts);

}  // namespace granular
