// The sample's stress tensor from its contact forces, and the invariants the study reports.
//
//   sigma_ij = (1/V) sum_c f_i^c l_j^c
// over every contact c, with f the force on contactor b and l the branch vector from a's centre
// to b's (minimum image across the period). A contact with a wall line has no second centre:
// its branch runs from the grain's centre to the contact point (the wall's share of the
// boundary term). A grain glued to a wall adds a virtual contact from its centre to the wall
// line, carrying the force it takes from the free grains: the sum then spans the whole height
// between the wall lines, as V does. p = (s1 + s2)/2 and q = (s1 - s2)/2 from the principal
// stresses s1 >= s2.
#pragma once

#include <vector>

#include "analysis/stress_state.hpp"
#include "engine/world.hpp"

namespace granular {

// Compression is counted positive (the usual convention of granular mechanics): with the
// normal from a to b, a compressive contact pushes b along +n, so f . l > 0 in compression
// and no sign change is needed.
StressState contact_stress(const World& world, const std::vector<ContactRecord>& contacts,
                           double volume);

}  // namespace granular
