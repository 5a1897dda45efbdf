// The rows that still change: extra sweeps of the accelerated solve where the error is
// (Settings::hot_row_fraction). The serial solve (nlgs_anderson.cpp) takes one set over all its
// rows; the partitioned one (nlgs_partitioned.cpp) one per thread over its strip's rows.
//
// Why. The error a partly converged solve leaves sits in a few grains. Against a tight solve
// of the same step (bench/error_modes.cpp, 4 000-grain sheared packing, NLGS after 20 to 1 000
// passes), the 1 % of grains with the largest velocity error carry 57-84 % of its energy and
// the 5 % carry 87-98 %, while rigid motions of cells four mean sizes wide carry 45-70 % and of
// cells sixteen wide 3-19 %: the slow error is local, not a smooth large-scale mode. A sweep
// of every row spends most of its visits on rows that have converged.
//
// What. From map kHotStart of the accelerated iteration on, on every kHotRefresh-th map, the
// change of each row's impulse over the map's symmetric pair is weighed by the diagonal of its
// Delassus block (Wnn dn^2 + Wtt dt^2, so that rows of light and heavy grains compare), and the
// rows of the largest `fraction` of changes are marked, with every row that shares a body with
// one of them. A body that cannot move (every axis imposed) passes no mark on, since it couples
// none of its rows; nor does one with more than kWallRows rows (a wall free in y under a wide
// sample), which would mark a whole layer for every grain near it. Every map then adds
// kHotSweeps symmetric sweeps over the marked rows, in ascending order forward and descending
// backward, after its pair. The visits are NLGS visits (nlgs_kernel.hpp), so the map's fixed
// points are the NLGS ones and the same convergence check applies; the marked set changes only
// on a selecting map, so between two of them the map is one function of the impulses. The
// acceleration's history is kept across a selection (its differences then mix two maps for a
// few iterations; the restart on a growing residual, anderson_iteration.hpp, catches a mix that
// does not help).
//
// When. The sweeps pay where the change is concentrated in few rows, and cost where it is not.
// On the benchmarks' packings of elongated grains the marked 5 % of rows carry 98-100 % of the
// change on nine selections in ten; on 1 000 disks a median of 47 % (41 % to 98 %). So a
// selection whose marked changes carry less than kHotShare of the whole marks nothing; and the
// first selection waits for map kHotStart, since the first maps' changes are concentrated on
// every packing (the warm start's errors at new and lost contacts) and a solve that converges
// in a few dozen maps loses to the extra sweeps.
//
// Measured (bench/solver_variants.cpp --same-problems, 20 recorded problems a packing;
// docs/performance.md, "Contact solve"), a fraction of 0.05 against the accelerated solve
// without hot rows (blocked, the default): on one thread 1 000 disks the same solves
// (no selection passes the share rule), 1 000 grains 118 passes against 128, 4 000 grains 468
// against 774 (0.71-0.92 of the time), 10 000 grains 400 against 758 (0.48-0.57 of the time,
// 11.4 times below NLGS); on two threads 4 000 grains 523 against 684, 10 000 grains 471 against
// 608; case B's packings (elongation falling with size) 177 against 207 at 1 000 grains, 317
// against 445 at 4 000, and on two threads 382 against 349 (the one loss measured). Without the
// two rules above the 1 000 disks took 2.9 times the passes (531 against 181
// over 40 problems) and 1 000 grains 15-20 % more. The values were chosen from fractions 0.01 to
// 0.1, 2 to 10 sweeps, a selection on every map, every 5 to 30 maps or once a step (once a step:
// twice the passes; every map: the selection's own cost), first selections at maps 0 to 100 and
// shares 0.9 to 0.99. Tried and not kept: hot rows on the partitioned solve's interface and rest
// rows too (one more meeting a map, 510 and 508 passes against 520 at 10 000 grains on two
// threads).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "engine/nlgs.hpp"

namespace granular::nlgs_detail {

inline constexpr int kHotSweeps = 5;
inline constexpr int kHotRefresh = 20;
inline constexpr int kWallRows = 64;
// The first selection is on map kHotStart: a solve that converges in fewer maps (most at 1 000
// grains) runs as without hot rows.
inline constexpr int kHotStart = 20;
// A selection whose marked changes carry less than this share of the whole change marks
// nothing: the map goes without hot sweeps until the next selection.
inline constexpr double kHotShare = 0.9;

// Whether map `map` (counted from 0 in a solve) selects.
inline bool selects(int map) {
  return map >= kHotStart && (map - kHotStart) % kHotRefresh == 0;
}

class HotRows {
 public:
  // Prepares for a solve of `rows` over `bodies`: which rows each body touches, and which
  // bodies pass a mark on.
  void reset(std::span<const SolverRow> rows, std::span<const SolverBody> bodies);
  // Before a selecting pair: the impulses it starts from.
  void remember(std::span<const SolverRow> rows);
  // After it: marks the rows whose change since remember() is among the largest `fraction`
  // (clamped to [0, 1]; above zero), and the rows sharing with one of them a body that passes
  // marks on; or none, where those largest changes carry less than kHotShare of the whole.
  void select(std::span<const SolverRow> rows, double fraction);
  // kHotSweeps symmetric sweeps over the marked rows; returns the row visits made.
  std::size_t sweep(SolverBody* bodies, SolverRow* rows, double omega) const;
  // The marked rows, ascending.
  std::span<const std::uint32_t> marked() const { return hot_; }

 private:
  std::vector<std::uint32_t> start_, list_;  // rows of body i: list_[start_[i] .. start_[i+1])
  std::vector<std::uint32_t> fill_;
  std::vector<double> before_, change_, order_;
  std::vector<std::uint8_t> row_mark_, body_mark_, spreads_;
  std::vector<std::uint32_t> hot_;
};

}  // namespace granular::nlgs_detail
