// Broad phase: all pairs of axis-aligned boxes that overlap, for boxes of very different sizes.
//
// A uniform grid whose cell is about the size of a typical box (not of the largest one); a box
// is inserted in every cell it covers, so a large or elongated grain costs a few cells instead
// of making every cell large. A pair is reported once, from the cell that holds the lower-left
// corner of the intersection of the two boxes. The grid wraps in x when a period is given.
// All storage is kept between calls, so a rebuild allocates nothing once sizes are stable.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "engine/aabb.hpp"
#include "geometry/period.hpp"

namespace granular {

struct BroadPair {
  std::uint32_t i, j;  // i < j, indices into the box array
};

class BroadPhase {
 public:
  // Replaces pairs() by every pair (i < j) of boxes that overlap (touching counts), with x
  // taken modulo period.length when the period is active. Pairs come out sorted by (i, j).
  // Precondition with a period: every box is narrower than half the period (checked; throws
  // std::invalid_argument naming the box otherwise).
  void find_pairs(std::span<const Aabb> boxes, const Period& period);

  const std::vector<BroadPair>& pairs() const { return pairs_; }

  // Cell edge used by the last call (for tests and benchmarks).
  double cell_size() const { return cell_size_; }

 private:
  struct Grid;
  Grid make_grid(std::size_t n, double size_sum, double x_min, double x_max, double y_min,
                 double y_max, const Period& period) const;
  template <bool kPeriodic>
  void build(std::span<const Aabb> boxes, const Grid& g);
  template <bool kPeriodic>
  void collect(std::size_t n, const Grid& g);

  // A box's copy, with its cell range and its index in the caller's array. Its first
  // unwrapped column is col0 + wraps * nx, col0 in [0, nx); without a period wraps is 0.
  struct Entry {
    Aabb box;
    std::int32_t col0, wraps, cy0, cy1, span_x;
    std::uint32_t index;
  };

  std::vector<BroadPair> pairs_;
  std::vector<std::uint32_t> cell_start_;  // where each cell's four runs start (see .cpp)
  std::vector<std::uint32_t> cell_items_;  // positions in entries_, grouped by cell
  std::vector<std::int32_t> box_cx0_, box_cy0_, box_cx1_, box_cy1_;  // unwrapped cell ranges
  std::vector<std::uint32_t> home_start_;  // counting sort of boxes by lower-left cell
  std::vector<Entry> entries_;             // the boxes, sorted by lower-left cell
  std::vector<BroadPair> pair_scratch_;    // pairs in cell order, before sorting
  std::vector<BroadPair> pair_by_j_;       // pairs after the first sorting pass
  std::vector<std::uint32_t> pair_count_;  // counting sorts of pairs
  double cell_size_ = 0.0;
};

}  // namespace granular
