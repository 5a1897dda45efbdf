// The NLGS sweep on several threads, by domain partition (docs/performance.md, "Parallel solve").
//
// The box is cut along x into T strips (T = threads) holding equal numbers of contacts, each
// swept by its own thread. A contact falls in one of three groups:
//   1. inside strip k: both bodies in strip k (or fixed, see below), swept by thread k;
//   2. on interface k, between strip k and strip k + 1 (mod T in a periodic box): swept by
//      thread k after every thread has finished group 1;
//   3. the rest: contacts of bodies that span the box (a wall with the grains glued to it, free
//      in y), and interface contacts that would share a body with another interface (strips
//      narrower than about two grains): swept by thread 0 alone, after group 2.
// Within a group no two threads touch the same body, so each sweep is plain Gauss-Seidel in
// the order [strips | interfaces | rest] forward and its reverse backward (the symmetric sweep of
// the serial solver), with two or three barriers per sweep: far fewer meetings than a graph
// colouring (one per colour per sweep), which does not pay on two cores. Fixed bodies (no free
// axis) are read by every thread and never change; each thread gets its own copy, so no two
// threads write the same memory.
//
// The Anderson-accelerated solve (nlgs_anderson.hpp) runs on the same partition: the map it
// accelerates is this symmetric sweep pair, its per-row passes are split like the sweep, and its
// sums are combined in member order (anderson_iteration.hpp).
//
// With hot rows (Settings::hot_row_fraction, hot_rows.hpp) each thread marks and sweeps the
// rows of its own strip that still change, after the map's pair and without a meeting; the
// rows of the interfaces and the rest are never hot.
//
// The blocked schedule of the serial sweep (nlgs.hpp, Settings::sweep_block_rows) does not
// apply here: each thread's strip is half the working set already, and blocking the strips was
// no faster per sweep (10 000 grains on 2 threads: 5.26 against 5.23 ns of wall time per contact)
// while the iteration needed more sweeps (4 000 grains, Anderson: 0.043 against 0.037 s per
// step; 10 000 grains, NLGS: 1.01 against 0.93 s per step).
//
// For a given thread count the result is deterministic: the groups depend only on the
// positions, and each group's order is the rows' order. It differs from the serial sweep (and
// from another thread count) by the visiting order, i.e. within the solver tolerance.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "engine/anderson_iteration.hpp"
#include "engine/hot_rows.hpp"
#include "engine/nlgs.hpp"
#include "engine/nlgs_kernel.hpp"
#include "engine/thread_team.hpp"

namespace granular {

// Where the partition may put a body.
inline constexpr std::uint8_t kBodyFixed = 0xFF;   // no free axis: never changes
inline constexpr std::uint8_t kBodySpread = 0xFE;  // spans the box (a wall): group 3 only

// Counts of the last partition, for reports and benchmarks.
struct PartitionStats {
  int threads = 1;
  std::vector<int> strip_rows, interface_rows;
  int rest_rows = 0;
};

class PartitionedNlgs {
 public:
  // Throws std::invalid_argument for threads < 2.
  explicit PartitionedNlgs(int threads);

  int threads() const { return team_.size(); }

  // Solves like solve_nlgs, or like solve_nlgs_anderson when settings.solver is Anderson (the
  // same iteration, anderson_iteration.hpp, over these sweeps). `body_x` is each body's x (wrapped
  // into the period when there is one); `body_kind` is kBodySpread for a body that spans the box
  // and 0 otherwise (a body with no free axis is recognised by its inverse masses); `row_x` is the
  // x of each contact point. period_length 0 means a box without periodic boundary (the strips then
  // span the bodies' x range). Throws std::invalid_argument for spans of the wrong sizes or another
  // body_kind.
  NlgsResult solve(std::span<SolverBody> bodies, std::span<SolverRow> rows,
                   std::span<const double> body_x, std::span<const std::uint8_t> body_kind,
                   std::span<const double> row_x, double period_origin, double period_length,
                   const Settings& settings);

  const PartitionStats& last_partition() const { return stats_; }

 private:
  void partition(std::span<const SolverBody> bodies, std::span<const SolverRow> rows,
                 std::span<const double> body_x, std::span<const std::uint8_t> body_kind,
                 std::span<const double> row_x, double period_origin, double period_length);

  ThreadTeam team_;
  PartitionStats stats_;
  // Scratch, kept between steps so a step allocates nothing once sizes settle.
  std::vector<std::uint8_t> zone_;     // per body: strip, kBodyFixed or kBodySpread
  std::vector<std::uint32_t> bin_;     // per body: its bin along x
  std::vector<std::uint32_t> weight_;  // per bin: contacts of its bodies
  std::vector<std::uint8_t> strip_of_bin_;
  std::vector<double> boundary_;            // per strip: the x where it starts
  std::vector<std::uint16_t> claimed_;      // per body: interface + 1 claiming it, 0 if none
  std::vector<std::uint32_t> group_of_;     // per row: its group (strips, interfaces, rest)
  std::vector<std::uint32_t> order_;        // rows in group order
  std::vector<std::uint32_t> group_start_;  // 2T + 2 offsets into order_
  std::vector<std::uint32_t> cursor_;
  std::vector<std::uint32_t> new_index_;   // per body: its place in work_bodies_
  std::vector<std::uint32_t> fixed_copy_;  // per body: its index among the fixed bodies
  std::vector<SolverBody> work_bodies_;
  std::vector<SolverRow> work_rows_;
  std::vector<nlgs_detail::CheckSums> partial_;
  std::vector<double> partial_sums_;       // the Anderson iteration's sums, per member
  anderson_detail::Vectors anderson_;      // the Anderson iteration's vectors, in work_rows_ order
  std::vector<nlgs_detail::HotRows> hot_;  // per strip, with Settings::hot_row_fraction > 0
};

}  // namespace granular
