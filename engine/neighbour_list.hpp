// Candidate pairs of contactors, gathered with a margin and reused across steps while valid.
//
// Every contactor's box is grown by (alert + skin) / 2 on each side, so a pair left out is
// at least alert + skin apart at the rebuild. The list stays valid while no contactor has moved
// (translation plus the rotation of its core ends) by (skin - |change of period|) / 2 or more:
// then any pair left out is still more than alert apart, and the narrow phase, which
// only keeps gaps below alert, finds exactly the contacts a fresh rebuild would. That is why a
// restart may rebuild at a different step and still reproduce a run bit for bit.
#pragma once

#include <cstdint>
#include <vector>

#include "engine/bodies.hpp"
#include "engine/broad_phase.hpp"
#include "geometry/period.hpp"

namespace granular {

// A pair in narrow-phase order: kind(a) <= kind(b) (disk < RCR < wall), and a < b when the
// kinds are equal. The list is sorted by (min(a, b), max(a, b)), the contacts' key order.
struct CandidatePair {
  ContactorId a, b;
};

class NeighbourList {
 public:
  // Rebuilds the list when it is no longer valid (or when `force`); returns true if it did.
  bool update(const ContactorTable& contactors, const BodyTable& bodies, const Period& period,
              double alert, double skin, bool force);

  const std::vector<CandidatePair>& pairs() const { return pairs_; }
  long rebuilds() const { return rebuilds_; }
  double cell_size() const { return broad_.cell_size(); }

 private:
  bool still_valid(const ContactorTable& contactors, const Period& period, double skin) const;
  void rebuild(const ContactorTable& contactors, const BodyTable& bodies, const Period& period,
               double alert, double skin);

  BroadPhase broad_;
  std::vector<Aabb> boxes_;
  std::vector<ContactorId> box_owner_;  // contactor of each box (grains only)
  std::vector<ContactorId> walls_;
  std::vector<Vec2> ref_centre_, ref_axis_;
  double ref_period_ = -1.0;
  std::vector<CandidatePair> pairs_;
  std::vector<std::uint64_t> sort_keys_;
  long rebuilds_ = 0;
};

}  // namespace granular
