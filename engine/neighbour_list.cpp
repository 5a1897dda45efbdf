#include "engine/neighbour_list.hpp"

#include <algorithm>
#include <cmath>

namespace granular {

namespace {

std::uint64_t pair_key(ContactorId a, ContactorId b) {
  const ContactorId lo = std::min(a, b), hi = std::max(a, b);
  return (static_cast<std::uint64_t>(lo) << 32) | hi;
}

}  // namespace

bool NeighbourList::still_valid(const ContactorTable& c, const Period& period, double skin) const {
  if (ref_centre_.size() != c.size() || period.active() != (ref_period_ > 0.0)) return false;
  // A change of period brings pairs across the boundary closer by up to |dL|; each contactor
  // keeps half of what is left of the skin.
  const double limit = 0.5 * (skin - std::abs(period.length - ref_period_));
  for (std::size_t k = 0; k < c.size(); ++k) {
    const Vec2 d(period.min_image(c.centre[k].x() - ref_centre_[k].x()),
                 c.centre[k].y() - ref_centre_[k].y());
    // The core ends move by at most |d| + h |axis change|; a wall only moves in y.
    double moved = c.kind[k] == ShapeKind::Wall ? std::abs(d.y()) : d.norm();
    if (c.half_length[k] > 0.0) moved += c.half_length[k] * (c.axis[k] - ref_axis_[k]).norm();
    if (!(moved < limit)) return false;  // also catches NaN
  }
  return true;
}

bool NeighbourList::update(const ContactorTable& contactors, const BodyTable& bodies,
                           const Period& period, double alert, double skin, bool force) {
  if (!force && still_valid(contactors, period, skin)) return false;
  rebuild(contactors, bodies, period, alert, skin);
  return true;
}

void NeighbourList::rebuild(const ContactorTable& c, const BodyTable& bodies, const Period& period,
                            double alert, double skin) {
  ++rebuilds_;
  ref_centre_ = c.centre;
  ref_axis_ = c.axis;
  ref_period_ = period.length;

  const double margin = 0.5 * (alert + skin);
  boxes_.clear();
  box_owner_.clear();
  walls_.clear();
  for (ContactorId k = 0; k < c.size(); ++k) {
    if (c.kind[k] == ShapeKind::Wall) {
      walls_.push_back(k);
      continue;
    }
    const Vec2 half(std::abs(c.axis[k].x()) * c.half_length[k] + c.radius[k] + margin,
                    std::abs(c.axis[k].y()) * c.half_length[k] + c.radius[k] + margin);
    boxes_.push_back({c.centre[k].x() - half.x(), c.centre[k].y() - half.y(),
                      c.centre[k].x() + half.x(), c.centre[k].y() + half.y()});
    box_owner_.push_back(k);
  }

  // Pairs that can never interact: two contactors of one body, or of two bodies that cannot
  // move at all.
  auto interacting = [&](ContactorId a, ContactorId b) {
    const BodyId ba = c.body[a], bb = c.body[b];
    return ba != bb && (bodies.movable(ba) || bodies.movable(bb));
  };
  auto oriented = [&](ContactorId a, ContactorId b) {
    if (c.kind[a] > c.kind[b] || (c.kind[a] == c.kind[b] && a > b)) std::swap(a, b);
    return CandidatePair{a, b};
  };

  pairs_.clear();
  broad_.find_pairs(boxes_, period);
  for (const BroadPair& p : broad_.pairs()) {
    const ContactorId a = box_owner_[p.i], b = box_owner_[p.j];
    if (interacting(a, b)) pairs_.push_back(oriented(a, b));
  }
  for (ContactorId w : walls_) {
    const double level = c.centre[w].y();
    const int side = c.wall_side[w];
    for (std::size_t i = 0; i < boxes_.size(); ++i) {
      // Distance from the wall to the grown box, in the direction of the grains.
      const double d = side > 0 ? boxes_[i].lo_y - level : level - boxes_[i].hi_y;
      if (d < margin && interacting(box_owner_[i], w)) pairs_.push_back(oriented(box_owner_[i], w));
    }
  }

  // Key order, so contacts come out sorted and the warm start is a merge.
  sort_keys_.resize(pairs_.size());
  bool sorted = true;
  for (std::size_t i = 0; i < pairs_.size(); ++i) {
    sort_keys_[i] = pair_key(pairs_[i].a, pairs_[i].b);
    if (i > 0 && sort_keys_[i] < sort_keys_[i - 1]) sorted = false;
  }
  if (!sorted) {
    std::sort(pairs_.begin(), pairs_.end(), [](const CandidatePair& x, const CandidatePair& y) {
      return pair_key(x.a, x.b) < pair_key(y.a, y.b);
    });
  }
}

}  // namespace granular
