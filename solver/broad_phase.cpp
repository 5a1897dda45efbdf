#include "broad_phase.hpp"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

namespace granular {
namespace {

// Cell indices are stored as int32; a periodic box this many cells from the origin is refused
// rather than silently wrapped.
constexpr double kMaxCellIndex = 1073741824.0;  // 2^30

// Grids with more cells than this many times the box count waste time clearing counts.
constexpr double kMaxCellsPerBox = 4.0;

// floor() for |v| < 2^30; std::floor is a library call on baseline x86-64 and this runs four
// times per box.
inline std::int32_t floor_int(double v) {
  const auto t = static_cast<std::int32_t>(v);
  return t - static_cast<std::int32_t>(v < static_cast<double>(t));
}

inline std::int32_t wrap_index(std::int64_t u, std::int32_t n) {
  const auto r = static_cast<std::int32_t>(u % n);
  return r < 0 ? r + n : r;
}

[[noreturn]] void throw_bad_box(std::size_t i, const Aabb& b) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "BroadPhase: box %zu is not a finite box with lo <= hi: x [%.17g, %.17g], "
                "y [%.17g, %.17g]",
                i, b.lo_x, b.hi_x, b.lo_y, b.hi_y);
  throw std::invalid_argument(buf);
}

[[noreturn]] void throw_too_wide(std::size_t i, double width, const Period& period) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "BroadPhase: box %zu has width %.17g, not narrower than half the period "
                "(length %.17g, origin %.17g)",
                i, width, period.length, period.origin);
  throw std::invalid_argument(buf);
}

}  // namespace

// Everything the pair loop needs about the grid, computed once per call.
struct BroadPhase::Grid {
  std::int32_t nx = 1, ny = 1;
  double x0 = 0.0, y0 = 0.0;          // where cell 0 starts
  double inv_cx = 1.0, inv_cy = 1.0;  // cells per unit length
  double tol = 0.0;                   // periodic x: widening of a box's cell range, in cells
  double length = 0.0, half = 0.0;    // period and half of it (0 when not periodic)
  double cell_y = 0.0;                // edge in y (and in x, except that a period rounds it)
};

void BroadPhase::find_pairs(std::span<const Aabb> boxes, const Period& period) {
  const std::size_t n = boxes.size();
  if (n == 0) {
    pairs_.clear();
    cell_size_ = 0.0;
    return;
  }
  if (n > std::numeric_limits<std::uint32_t>::max()) {
    throw std::length_error("BroadPhase: more boxes than 32-bit indices can name");
  }
  const bool periodic = period.active();

  // Validation happens before any state changes, so a throwing call leaves pairs() as it was.
  double size_sum = 0.0;
  double x_min = boxes[0].lo_x, x_max = boxes[0].hi_x;
  double y_min = boxes[0].lo_y, y_max = boxes[0].hi_y;
  const double half_period = 0.5 * period.length;
  for (std::size_t i = 0; i < n; ++i) {
    const Aabb& b = boxes[i];
    const double w = b.hi_x - b.lo_x, h = b.hi_y - b.lo_y;
    // Catches NaN, infinities and inverted boxes at once: their extents are NaN, inf or < 0.
    if (!(w >= 0.0 && w <= DBL_MAX && h >= 0.0 && h <= DBL_MAX)) throw_bad_box(i, b);
    if (periodic && !(w < half_period)) throw_too_wide(i, w, period);
    size_sum += std::max(w, h);
    x_min = std::min(x_min, b.lo_x);
    x_max = std::max(x_max, b.hi_x);
    y_min = std::min(y_min, b.lo_y);
    y_max = std::max(y_max, b.hi_y);
  }

  const Grid g = make_grid(n, size_sum, x_min, x_max, y_min, y_max, period);
  if (periodic) {
    // Monotone in x, so the extreme boxes bound every cell index.
    const double lo = (x_min - g.x0) * g.inv_cx - g.tol, hi = (x_max - g.x0) * g.inv_cx + g.tol;
    if (!(lo > -kMaxCellIndex && hi < kMaxCellIndex)) {
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "BroadPhase: boxes reach x = %.17g .. %.17g, too many periods (length "
                    "%.17g, origin %.17g) away from the origin",
                    x_min, x_max, period.length, period.origin);
      throw std::invalid_argument(buf);
    }
  }

  if (periodic) {
    build<true>(boxes, g);
    collect<true>(boxes, g);
  } else {
    build<false>(boxes, g);
    collect<false>(boxes, g);
  }
  cell_size_ = g.cell_y;
}

BroadPhase::Grid BroadPhase::make_grid(std::size_t n, double size_sum, double x_min, double x_max,
                                       double y_min, double y_max, const Period& period) const {
  const bool periodic = period.active();
  const double nd = static_cast<double>(n);
  const double wx = periodic ? period.length : x_max - x_min;
  const double wy = y_max - y_min;
  const double max_cells = kMaxCellsPerBox * nd;

  double cell = size_sum / nd;
  if (!(cell > 0.0)) cell = std::max(wx, wy) / std::sqrt(nd);  // every box is a point
  if (!(cell > 0.0)) cell = 1.0;                               // ... and all the same point
  // These bounds alone keep the count within ~3x the limit (see the loop), so it ends fast.
  cell = std::max({cell, std::sqrt(wx * wy / max_cells), wx / max_cells, wy / max_cells});

  double fnx = 1.0, fny = 1.0, cell_y = cell;
  for (;;) {
    fnx = periodic ? std::max(1.0, std::floor(period.length / cell))
                   : std::max(1.0, std::ceil(wx / cell));
    // With a period the x edge is length / nx >= cell; using it in y too keeps cells square.
    cell_y = periodic ? std::max(cell, period.length / fnx) : cell;
    fny = std::max(1.0, std::ceil(wy / cell_y));
    if (fnx * fny <= max_cells || fnx * fny <= 4.0) break;
    cell *= 1.1;
  }

  Grid g;
  g.nx = static_cast<std::int32_t>(fnx);
  g.ny = static_cast<std::int32_t>(fny);
  g.y0 = y_min;
  g.inv_cy = 1.0 / cell_y;
  if (periodic) {
    g.x0 = period.origin;
    g.inv_cx = fnx / period.length;
    g.length = period.length;
    g.half = 0.5 * period.length;
    // The overlap test of a pair across the seam compares lo_i with hi_j + k * length, which
    // rounds differently from the cell indices of hi_j and lo_i. Widening every range by a
    // bound on that rounding (a few ulps of the largest coordinate, in cells) guarantees that
    // two boxes the test calls overlapping share a cell; the dedup rule stays exact because it
    // only compares the stored integer ranges.
    const double scale =
        std::max(std::abs(x_min), std::abs(x_max)) + std::abs(period.origin) + period.length;
    g.tol = 16.0 * DBL_EPSILON * scale * g.inv_cx;
  } else {
    g.x0 = x_min;
    g.inv_cx = 1.0 / cell;
  }
  g.cell_y = cell_y;
  return g;
}

template <bool kPeriodic>
void BroadPhase::build(std::span<const Aabb> boxes, const Grid& g) {
  const std::size_t n = boxes.size();
  const std::size_t n_cells = static_cast<std::size_t>(g.nx) * static_cast<std::size_t>(g.ny);
  box_cx0_.resize(n);
  box_cy0_.resize(n);
  box_cx1_.resize(n);
  box_cy1_.resize(n);
  cell_start_.assign(n_cells + 1, 0);

  const auto clamp_cell = [](double v, std::int32_t count) {
    // Clamping in double first keeps the conversion defined for any finite v.
    return floor_int(std::clamp(v, 0.0, static_cast<double>(count - 1)));
  };
  std::uint64_t total = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Aabb& b = boxes[i];
    std::int32_t cx0, cx1;
    if constexpr (kPeriodic) {
      cx0 = floor_int((b.lo_x - g.x0) * g.inv_cx - g.tol);
      cx1 = floor_int((b.hi_x - g.x0) * g.inv_cx + g.tol);
    } else {
      cx0 = clamp_cell((b.lo_x - g.x0) * g.inv_cx, g.nx);
      cx1 = clamp_cell((b.hi_x - g.x0) * g.inv_cx, g.nx);
    }
    const std::int32_t cy0 = clamp_cell((b.lo_y - g.y0) * g.inv_cy, g.ny);
    const std::int32_t cy1 = clamp_cell((b.hi_y - g.y0) * g.inv_cy, g.ny);
    box_cx0_[i] = cx0;
    box_cx1_[i] = cx1;
    box_cy0_[i] = cy0;
    box_cy1_[i] = cy1;
    // A range of nx or more unwrapped cells covers every column; each column once.
    const std::int32_t span_x = std::min(cx1 - cx0 + 1, g.nx);
    const std::int32_t first_x = kPeriodic ? wrap_index(cx0, g.nx) : cx0;
    for (std::int32_t cy = cy0; cy <= cy1; ++cy) {
      std::uint32_t* row = cell_start_.data() + static_cast<std::size_t>(cy) * g.nx;
      std::int32_t cx = first_x;
      for (std::int32_t s = 0; s < span_x; ++s) {
        ++row[cx];
        if (++cx == g.nx) cx = 0;
      }
    }
    total += static_cast<std::uint64_t>(span_x) * static_cast<std::uint64_t>(cy1 - cy0 + 1);
  }
  if (total > std::numeric_limits<std::uint32_t>::max()) {
    throw std::length_error("BroadPhase: more box-cell entries than 32-bit offsets can hold");
  }

  // Inclusive prefix sums, then filling by pre-decrement turns each entry into its cell's
  // start; filling in decreasing box order leaves every cell sorted by increasing index,
  // which the pair loop relies on.
  std::uint32_t run = 0;
  for (std::size_t c = 0; c < n_cells; ++c) {
    run += cell_start_[c];
    cell_start_[c] = run;
  }
  cell_start_[n_cells] = run;
  cell_items_.resize(run);
  for (std::size_t i = n; i-- > 0;) {
    const std::int32_t span_x = std::min(box_cx1_[i] - box_cx0_[i] + 1, g.nx);
    const std::int32_t first_x = kPeriodic ? wrap_index(box_cx0_[i], g.nx) : box_cx0_[i];
    for (std::int32_t cy = box_cy0_[i]; cy <= box_cy1_[i]; ++cy) {
      std::uint32_t* row = cell_start_.data() + static_cast<std::size_t>(cy) * g.nx;
      std::int32_t cx = first_x;
      for (std::int32_t s = 0; s < span_x; ++s) {
        cell_items_[--row[cx]] = static_cast<std::uint32_t>(i);
        if (++cx == g.nx) cx = 0;
      }
    }
  }
}

template <bool kPeriodic>
void BroadPhase::collect(std::span<const Aabb> boxes, const Grid& g) {
  pairs_.clear();
  const std::size_t n = boxes.size();
  const std::uint32_t* items = cell_items_.data();
  const std::int32_t* cx0s = box_cx0_.data();
  const std::int32_t* cy0s = box_cy0_.data();

  // Box-major order makes the output sorted by i for free; only the few j of one i need
  // sorting, instead of sorting every pair at the end.
  for (std::size_t i = 0; i < n; ++i) {
    const Aabb a = boxes[i];
    const auto ui = static_cast<std::uint32_t>(i);
    const std::int32_t cx0_i = cx0s[i], cy0_i = cy0s[i];
    const std::size_t group = pairs_.size();
    const std::int32_t span_x = std::min(box_cx1_[i] - cx0_i + 1, g.nx);
    const std::int32_t first_x = kPeriodic ? wrap_index(cx0_i, g.nx) : cx0_i;
    for (std::int32_t cy = cy0_i; cy <= box_cy1_[i]; ++cy) {
      const std::uint32_t* row = cell_start_.data() + static_cast<std::size_t>(cy) * g.nx;
      std::int32_t cx = first_x;
      for (std::int32_t s = 0; s < span_x; ++s) {
        const std::uint32_t begin = row[cx];
        // Cells are sorted by index: walking down from the end visits exactly the j > i.
        for (std::uint32_t p = row[cx + 1]; p > begin;) {
          const std::uint32_t j = items[--p];
          if (j <= ui) break;
          // Report only from the row, then the column, of the intersection's lower-left cell.
          if (std::max(cy0_i, cy0s[j]) != cy) continue;
          const Aabb& b = boxes[j];
          if (a.lo_y > b.hi_y || b.lo_y > a.hi_y) continue;
          if constexpr (kPeriodic) {
            // Image of j nearest to i, by the minimum image of lo_i - lo_j: with both boxes
            // narrower than half the period no other image can overlap. Below half a period
            // nearbyint would return 0, so the shortcut gives the same shift bit for bit.
            const double t = a.lo_x - b.lo_x;
            double shift = 0.0;
            std::int64_t k = 0;
            if (std::abs(t) > g.half) {
              const double r = std::nearbyint(t / g.length);
              shift = g.length * r;
              k = static_cast<std::int64_t>(r);
            }
            if (a.lo_x > b.hi_x + shift || b.lo_x + shift > a.hi_x) continue;
            const std::int64_t first = std::max<std::int64_t>(cx0_i, cx0s[j] + k * g.nx);
            if (wrap_index(first, g.nx) != cx) continue;
          } else {
            if (a.lo_x > b.hi_x || b.lo_x > a.hi_x) continue;
            if (std::max(cx0_i, cx0s[j]) != cx) continue;
          }
          pairs_.push_back({ui, j});
        }
        if (++cx == g.nx) cx = 0;
      }
    }
    const auto first = pairs_.begin() + static_cast<std::ptrdiff_t>(group);
    const auto by_j = [](const BroadPair& p, const BroadPair& q) { return p.j < q.j; };
    if (pairs_.end() - first > 32) {
      std::sort(first, pairs_.end(), by_j);
    } else {
      // Insertion sort: groups are a handful of pairs, mostly already in order.
      for (auto it = first; it != pairs_.end(); ++it) {
        const BroadPair v = *it;
        auto hole = it;
        for (; hole != first && (hole - 1)->j > v.j; --hole)
          *hole = *(hole - 1);
        *hole = v;
      }
    }
  }
}

}  // namespace granular
