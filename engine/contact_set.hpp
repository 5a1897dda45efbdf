// The contacts of one step: narrow phase over the candidate pairs, and the warm start that
// carries each contact's reaction over from the previous step by its stable identity.
#pragma once

#include <cstdint>
#include <vector>

#include "engine/bodies.hpp"
#include "engine/neighbour_list.hpp"
#include "geometry/period.hpp"

namespace granular {

// A contact's identity: the contactor pair (in key order, lo < hi) and the feature within it.
struct ContactKey {
  ContactorId lo, hi;
  std::uint8_t feature;

  friend bool operator<(const ContactKey& x, const ContactKey& y) {
    if (x.lo != y.lo) return x.lo < y.lo;
    if (x.hi != y.hi) return x.hi < y.hi;
    return x.feature < y.feature;
  }
  friend bool operator==(const ContactKey& x, const ContactKey& y) = default;
};

// Contacts as parallel arrays, sorted by key. a and b are in narrow-phase order (the normal
// points from a to b); rn and rt are impulses over the step along the normal and the tangent
// t = perp(normal), applied to b (and the opposite to a).
struct ContactList {
  std::vector<ContactKey> key;
  std::vector<ContactorId> a, b;
  std::vector<Vec2> point, normal;
  std::vector<double> gap;
  std::vector<Vec2> branch_shift;  // added to b's centre to get its minimum image near a
  std::vector<double> rn, rt;

  std::size_t size() const { return key.size(); }
  void clear();
};

// Fills `out` with every contact point of the candidate pairs whose gap is below alert.
// Reactions are zeroed. When `has_rcr` is false the scene holds no RCR and only the disk code
// paths run.
void detect_contacts(const ContactorTable& contactors, const std::vector<CandidatePair>& pairs,
                     const Period& period, double alert, bool has_rcr, ContactList& out);

// Copies the reactions of `previous` into the contacts of `current` with the same key (both
// sorted). Returns how many were carried over.
std::size_t warm_start(const ContactList& previous, ContactList& current);

}  // namespace granular
