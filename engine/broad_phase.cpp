// Broad phase implementation notes.
//
// Overlap rule, reproduced bit for bit by the brute-force reference in the tests: closed
// intervals in x and y. With a period, the box with the smaller lo_x is moved up by the whole
// number of periods nearest to the lo_x difference before comparing; moving the lower box
// (rather than "box j") makes the rounding independent of the order of the two boxes, which
// lets the pair loop test them in whatever order they sit in a cell.
//
// Grid: every box is in every cell its integer cell range covers. The range is computed once
// per box, and the dedup rule (report from the cell holding the lower-left cell of the
// intersection) compares only those integers, so each pair is reported exactly once. With a
// period, ranges are widened by a rounding bound (see make_grid) so that the floating-point
// overlap test never accepts a pair whose ranges miss each other.
//
// Speed: boxes are copied in cell order (locality whatever the caller's numbering), each
// cell's list is split into runs so that pairs the dedup rule would reject are never
// visited, and the pair test is branch-free (whether a candidate passes is close to a coin
// toss, so branches were mispredicted constantly). Output order comes from two counting
// sorts.
#include "engine/broad_phase.hpp"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace granular {
namespace {

// Cell indices are stored as int32; a periodic box this many cells from the origin is refused
// rather than silently wrapped.
constexpr double kMaxCellIndex = 1073741824.0;  // 2^30

// Each cell's list is kept as four runs (see build).
constexpr std::size_t kRuns = 4;

// Grids with more cells than this many times the box count waste time clearing counts.
constexpr double kMaxCellsPerBox = 4.0;

// floor() for |v| < 2^30; std::floor is a library call on baseline x86-64 and this runs four
// times per box.
inline std::int32_t floor_int(double v) {
  const auto t = static_cast<std::int32_t>(v);
  return t - static_cast<std::int32_t>(v < static_cast<double>(t));
}

// Column u of the unwrapped grid as col + wraps * n with col in [0, n). Boxes lie mostly
// within one period of the origin; the division (tens of cycles) is for the others.
struct Column {
  std::int32_t col, wraps;
};
inline Column split_column(std::int32_t u, std::int32_t n) {
  if (u >= 0 && u < n) return {u, 0};
  if (u < 0 && u >= -n) return {u + n, -1};
  std::int32_t wraps = u / n, col = u % n;
  if (col < 0) {
    col += n;
    --wraps;
  }
  return {col, wraps};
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

  if (!std::isfinite(x_max - x_min) || !std::isfinite(y_max - y_min)) {
    throw std::invalid_argument("BroadPhase: the boxes span more than a double can hold");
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
    collect<true>(n, g);
  } else {
    build<false>(boxes, g);
    collect<false>(n, g);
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
  cell_start_.assign(kRuns * n_cells + 1, 0);
  home_start_.assign(n_cells + 1, 0);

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
    const std::int32_t col0 = kPeriodic ? split_column(cx0, g.nx).col : cx0;
    ++home_start_[static_cast<std::size_t>(cy0) * g.nx + col0];
    // A range of nx or more unwrapped cells covers every column; each column once.
    const std::int32_t span_x = std::min(cx1 - cx0 + 1, g.nx);
    total += static_cast<std::uint64_t>(span_x) * static_cast<std::uint64_t>(cy1 - cy0 + 1);
  }
  if (total > std::numeric_limits<std::uint32_t>::max()) {
    throw std::length_error("BroadPhase: more box-cell entries than 32-bit offsets can hold");
  }

  // Boxes are copied in the row-major order of their lower-left cell: boxes that share cells
  // then sit close together in memory, whatever order the caller numbers them in, so the
  // pair loop below stays in cache. (Reading the caller's boxes by index made every
  // candidate a cache miss once the boxes outgrew L2.)
  std::uint32_t run = 0;
  for (std::size_t c = 0; c < n_cells; ++c) {
    const std::uint32_t count = home_start_[c];
    home_start_[c] = run;
    run += count;
  }
  entries_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t cx0 = box_cx0_[i], cy0 = box_cy0_[i];
    const Column c = kPeriodic ? split_column(cx0, g.nx) : Column{cx0, 0};
    const std::int32_t span_x = std::min(box_cx1_[i] - cx0 + 1, g.nx);
    entries_[home_start_[static_cast<std::size_t>(cy0) * g.nx + c.col]++] = {
        boxes[i], c.col, c.wraps, cy0, box_cy1_[i], span_x, static_cast<std::uint32_t>(i)};
  }

  // Cell lists hold positions in entries_. Each cell is split in four runs by whether the box
  // starts in the cell's row and in its column: a pair is reported only from the cell where
  // the later-starting box starts, in x and in y, so runs that cannot pair are never scanned.
  // The fill walks entries_ in order, so it writes the cell lists nearly in order too.
  const auto for_each_cell = [&g](const Entry& e, auto&& visit) {
    for (std::int32_t cy = e.cy0; cy <= e.cy1; ++cy) {
      const std::size_t row = static_cast<std::size_t>(cy) * g.nx;
      std::int32_t cx = e.col0;
      for (std::int32_t k = 0; k < e.span_x; ++k) {
        visit(kRuns * (row + cx) + (k != 0) + 2 * (cy != e.cy0));
        if (++cx == g.nx) cx = 0;
      }
    }
  };
  for (const Entry& e : entries_) {
    for_each_cell(e, [&](std::size_t run_index) { ++cell_start_[run_index]; });
  }
  run = 0;
  for (std::size_t c = 0; c < kRuns * n_cells; ++c) {
    run += cell_start_[c];
    cell_start_[c] = run;
  }
  cell_start_[kRuns * n_cells] = run;
  cell_items_.resize(run);
  for (std::size_t pos = n; pos-- > 0;) {
    for_each_cell(entries_[pos], [&](std::size_t run_index) {
      cell_items_[--cell_start_[run_index]] = static_cast<std::uint32_t>(pos);
    });
  }
}

template <bool kPeriodic>
void BroadPhase::collect(std::size_t n, const Grid& g) {
  const std::uint32_t* items = cell_items_.data();
  const Entry* entries = entries_.data();
  std::size_t kept = 0;

  // Tests e against the boxes at positions [first, last) of cell column cx. Whether a
  // candidate overlaps is close to a coin toss, so every test is folded into one flag without
  // branching: mispredictions dominated an earlier, branching version.
  const auto scan = [&](const Entry& e, const std::uint32_t* first, const std::uint32_t* last,
                        std::int32_t cx) {
    const double e_lo_x = e.box.lo_x, e_hi_x = e.box.hi_x;
    const double e_lo_y = e.box.lo_y, e_hi_y = e.box.hi_y;
    const std::int32_t e_col0 = e.col0, e_wraps = e.wraps;
    const std::uint32_t e_index = e.index;
    // Pairs are written unconditionally and kept by advancing the count, so the buffer needs
    // room for every candidate of this scan beyond what has been kept so far.
    const auto room = static_cast<std::size_t>(last - first);
    if (pair_scratch_.size() < kept + room) pair_scratch_.resize(2 * (kept + room));
    BroadPair* const out = pair_scratch_.data();
    for (const std::uint32_t* q = first; q != last; ++q) {
      const Entry& f = entries[*q];
      // Every test is symmetric in e and f, bit for bit, so which of the two has the smaller
      // index (a coin toss here) never needs a branch.
      bool keep = (e_lo_y <= f.box.hi_y) & (f.box.lo_y <= e_hi_y);
      if constexpr (kPeriodic) {
        double lo_e = e_lo_x, hi_e = e_hi_x, lo_f = f.box.lo_x, hi_f = f.box.hi_x;
        std::int32_t k = 0;  // f is compared at its image k periods away
        const double t = lo_e - lo_f;
        // Within half a period nearbyint(|t| / length) is 0, so skipping it is exact.
        if (std::abs(t) > g.half) [[unlikely]] {
          const double r = std::nearbyint(std::abs(t) / g.length);
          const double shift = g.length * r;
          if (t > 0.0) {
            lo_f += shift;
            hi_f += shift;
            k = static_cast<std::int32_t>(r);
          } else {
            lo_e += shift;
            hi_e += shift;
            k = -static_cast<std::int32_t>(r);
          }
        }
        keep &= (lo_e <= hi_f) & (lo_f <= hi_e);
        // The runs guarantee that one of the two starts in column cx; the wrap counts tell
        // whether that one is the later start, max(cx0_e, cx0_f + k nx) with cx0 = col0 +
        // wraps nx. Bit operations only: compilers turn std::max here into a branch.
        const std::int32_t dw = e_wraps - (f.wraps + k);
        const bool e_later = (dw > 0) | ((dw == 0) & (e_col0 >= f.col0));
        keep &= (e_later & (e_col0 == cx)) | (!e_later & (f.col0 == cx));
      } else {
        keep &= (e_lo_x <= f.box.hi_x) & (f.box.lo_x <= e_hi_x);
      }
      // min and max by masking, for the same reason.
      const std::uint32_t swap_mask =
          (e_index ^ f.index) & (0u - static_cast<std::uint32_t>(f.index < e_index));
      out[kept] = {e_index ^ swap_mask, f.index ^ swap_mask};
      kept += keep;
    }
  };

  for (std::int32_t cy = 0; cy < g.ny; ++cy) {
    for (std::int32_t cx = 0; cx < g.nx; ++cx) {
      // Runs: boxes starting in this row and column, in this row only, in this column only,
      // in neither. Pairs need one box starting in the row and one in the column.
      const std::uint32_t* runs =
          cell_start_.data() + kRuns * (static_cast<std::size_t>(cy) * g.nx + cx);
      const std::uint32_t both = runs[0], row_only = runs[1], col_only = runs[2], neither = runs[3],
                          end = runs[4];
      for (std::uint32_t p = both; p < row_only; ++p) {
        scan(entries[items[p]], items + p + 1, items + end, cx);
      }
      for (std::uint32_t p = row_only; p < col_only; ++p) {
        scan(entries[items[p]], items + col_only, items + neither, cx);
      }
    }
  }

  // Two stable counting sorts, by j then by i, give (i, j) order without comparisons. The
  // work buffers only ever grow, so nothing is allocated or cleared in steady state.
  const auto counting_sort = [&](const BroadPair* from, std::size_t count, BroadPair* to,
                                 auto key) {
    pair_count_.assign(n + 1, 0);
    for (std::size_t k = 0; k < count; ++k) {
      ++pair_count_[key(from[k]) + 1];
    }
    for (std::size_t i = 0; i < n; ++i) {
      pair_count_[i + 1] += pair_count_[i];
    }
    for (std::size_t k = 0; k < count; ++k) {
      to[pair_count_[key(from[k])]++] = from[k];
    }
  };
  if (pair_by_j_.size() < kept) pair_by_j_.resize(kept);
  pairs_.resize(kept);
  counting_sort(pair_scratch_.data(), kept, pair_by_j_.data(),
                [](const BroadPair& p) { return p.j; });
  counting_sort(pair_by_j_.data(), kept, pairs_.data(), [](const BroadPair& p) { return p.i; });
}

}  // namespace granular
