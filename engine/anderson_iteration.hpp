// The Anderson-accelerated iteration of the contact solve (nlgs_anderson.hpp explains the
// method), written once for the serial solve (nlgs_anderson.cpp) and the partitioned one on a
// team of threads (nlgs_partitioned.cpp). Internal to the solver.
//
// How the work splits. The per-contact work of an iteration is three passes over the rows:
// the symmetric pair of sweeps, a pass that reads the new impulses and forms the residual, the
// difference columns and their dot products (`measure`), and a pass that applies the
// extrapolated impulses to the bodies (`mix`). The few dozen numbers in between (the Gram
// matrix, its Cholesky factor, the coefficients gamma, the restart and stall decisions) are
// computed by every member of the team from the same combined sums, in the same order, so the
// members agree without talking and the result is deterministic for a given team size. Each
// member's passes cover its own rows (for the partitioned solve: its strip, its interface and,
// on member 0, the rest), so the per-row vectors of a member stay in its core's cache. `mix`
// writes the bodies, so it runs group by group with the same meetings as a sweep.
//
// The Team a member runs with provides:
//   SolverBody* bodies();  SolverRow* rows();
//   int sweep_pair();               // the map G: a forward and a backward sweep of every row
//                                   // (nlgs.hpp's blocked ones, for a blocked solve; with hot
//                                   // rows, hot_rows.hpp, their sweeps too); returns the row
//                                   // passes it took, the same on every member
//   int pair_passes();              // the most row passes sweep_pair can take (an upper bound,
//                                   // the same on every member)
//   void sweep_pass(bool forward);  // one unblocked sweep (the last ones under the cap)
//   void own_rows(F f);             // f(lo, hi) over this member's rows, no meeting
//   void own_rows_by_group(F f);    // the same, group by group with the sweep's meetings, then
//                                   // one more, so no two members write one body at once
//   void sum(double* v, int n);     // v[0..n) summed over the members in a fixed order
//   NlgsResult check();             // the convergence check, the same result on every member
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <limits>
#include <vector>

#include "engine/nlgs.hpp"

namespace granular::anderson_detail {

inline constexpr int kMaxMemory = 50;  // Settings::validate's bound on anderson_memory

// The iteration's vectors, two entries (rn, rt) per row in the solve's row order, shared by
// the members of a team (each touches its own rows' entries only). Kept between steps, so a
// step allocates nothing once sizes settle.
struct Vectors {
  std::vector<double> x;           // the iterate the sweeps start from
  std::vector<double> g[2], f[2];  // G(x) and G(x) - x, this iteration's and the previous one's
  // m columns of differences of g and f (a ring). Tried in single precision, which halves the
  // bytes an accelerated sweep reads beyond a plain one: at 10 000 grains the step took 8 %
  // longer than in double (0.504 against 0.467 s, medians of 5 alternating runs of
  // bench/solver_variants, with 128-byte rows; docs/performance.md, "Engine"), the conversions
  // costing more than the bytes saved.
  std::vector<double> dG, dF;
  std::size_t dim = 0;

  void resize(std::size_t rows, int memory);
};

// Columns and the layout of the sums `measure` produces: [|f|^2, dF_a . dF_next (q), dF_a . f (q)].
struct Pass {
  int cur = 0;   // g[cur], f[cur] receive this iteration's values; the other holds the previous
  int q = 0;     // columns once the new one is in (0: no new column this iteration)
  int next = 0;  // where the new column goes
  int memory = 0;
};

// x = the rows' impulses, for rows [lo, hi).
void load(const SolverRow* rows, std::size_t lo, std::size_t hi, Vectors& v);
// x = G(x), the rows' impulses as the sweeps left them, for rows [lo, hi).
void keep(std::size_t lo, std::size_t hi, Vectors& v, int cur);
// Reads rows [lo, hi): g[cur], f[cur], the new difference column (when q > 0) and adds this
// range's terms to sums[0 .. 1 + 2 memory).
void measure(const SolverRow* rows, std::size_t lo, std::size_t hi, Vectors& v, const Pass& p,
             double* sums);
// x = G(x) - dG gamma over the `stored` columns, projected on each contact's cone and applied
// to the bodies as a change of impulse, for rows [lo, hi).
void mix(SolverBody* bodies, SolverRow* rows, std::size_t lo, std::size_t hi, Vectors& v, int cur,
         const double* gamma, int stored);
// gamma solving (kept + a tiny ridge) gamma = rhs, over the first `stored` columns of the
// memory x memory matrix `kept`; rhs is overwritten by gamma. False when the factor fails.
bool least_squares(const double* kept, int stored, int memory, double* rhs, double* work);

// A stall: kStallChecks checks in a row without lowering the best residual of the step by the
// factor kStallGain. Then kPlainSweeps row passes of the map without mixing (plain symmetric
// sweeps, blocked ones for a blocked solve: nlgs.hpp; with hot rows, their sweeps too), and
// the acceleration starts
// again from an empty history. Restarts alone do not rule out a cycle: on a 60-grain sheared
// sample (tests/engine/data/anderson_cycle.snapshot) the iteration settled on a cycle of 80
// sweeps, its residual between 1 600 and 29 000 times the tolerance, to the cap of 10 000
// sweeps, where plain NLGS converges in 410; with these values it converges in 280. On the
// benchmark packings (bench/solver_variants, 60 steps) the mean count went 144 -> 140 at 1 000
// grains and 756 -> 706 at 4 000, and 525 -> 550 (median 430 -> 420) over 30 steps at 10 000.
// Tried and not kept: plain sweeps to the end of the step after 20 checks without a new
// lowest residual (4 000 grains: 1 603 sweeps per step and 5 steps capped, since NLGS cannot
// finish a hard step the acceleration finishes in 2 450); counting any new lowest residual as
// progress (the cycle's lowest value creeps down, 0.276 -> 0.275, and the stall is seen only
// after 2 000 sweeps); a factor of 0.5 (1 000 grains: 231 sweeps per step, stalls called while
// the acceleration is working).
inline constexpr int kStallChecks = 10;
inline constexpr double kStallGain = 0.9;
inline constexpr int kPlainSweeps = 100;

// The iteration, run by every member of the team. The rows must not be empty.
template <class Team>
NlgsResult iterate(Team& team, Vectors& v, const Settings& settings) {
  const int m = settings.anderson_memory;
  team.own_rows([&](std::size_t lo, std::size_t hi) { load(team.rows(), lo, hi, v); });
  // The small dense part, one copy per member: the Gram matrix of the columns held (kept), the
  // sums of a pass, and the factor's workspace.
  std::array<double, kMaxMemory * kMaxMemory> kept{}, work{};
  std::array<double, 1 + 2 * kMaxMemory> sums{};
  NlgsResult res;
  int stored = 0, next = 0;  // columns of dG, dF held; where the next one goes
  int cur = 0;
  double f_norm_prev = 0.0;
  bool have_prev = false;
  int done = 0, since_check = 0;
  double best = std::numeric_limits<double>::infinity();
  int checks_since_best = 0;
  int plain = 0;  // after a stall: plain symmetric sweeps left before the acceleration resumes
  auto checked = [&]() {
    since_check = 0;
    res = team.check();
    res.iterations = done;
    return res.converged || done >= settings.max_iterations;
  };
  while (true) {
    if (settings.max_iterations - done < team.pair_passes()) {
      // Fewer passes left under the cap than the map takes: plain single sweeps to the cap, so
      // a step never exceeds it.
      for (bool forward = true; done < settings.max_iterations; forward = !forward, ++done)
        team.sweep_pass(forward);
      checked();
      return res;
    }
    const int passes = team.sweep_pair();
    done += passes;
    since_check += passes;
    if (plain > 0) {
      plain -= passes;
      if ((since_check >= settings.check_every || done >= settings.max_iterations) && checked())
        return res;
      if (plain <= 0) {
        team.own_rows([&](std::size_t lo, std::size_t hi) { load(team.rows(), lo, hi, v); });
        stored = 0, next = 0, have_prev = false;
        best = std::numeric_limits<double>::infinity();
        checks_since_best = 0;
      }
      continue;
    }
    // One pass: G(x) from the rows, its residual, the new difference columns at slot `next`,
    // their products with the columns held (a new row of the Gram matrix) and the products
    // dF^T f the least squares need. The memory traffic of the mixing is what an accelerated
    // sweep costs beyond a plain one, so nothing is read twice.
    const Pass pass{cur, have_prev ? std::min(stored + 1, m) : 0, next, m};
    const int n_sums = 1 + 2 * m;
    std::fill(sums.begin(), sums.begin() + n_sums, 0.0);
    team.own_rows([&](std::size_t lo, std::size_t hi) {
      measure(team.rows(), lo, hi, v, pass, sums.data());
    });
    team.sum(sums.data(), n_sums);
    const double f_norm = sums[0];
    const double* dots = sums.data() + 1;
    double* rhs = sums.data() + 1 + m;
    // The map's residual grew: the extrapolation of the last iterate did not help. The history
    // is dropped, and this iterate is kept as the sweeps left it (no extrapolation).
    const bool restart = have_prev && f_norm > f_norm_prev;
    if (restart) {
      stored = 0, next = 0;
    } else if (pass.q > 0) {
      stored = pass.q;
      for (int a = 0; a < pass.q; ++a)
        kept[a * m + next] = kept[next * m + a] = dots[a];
      next = (next + 1) % m;
    }
    const int now = cur;
    cur = 1 - cur;  // g[now], f[now] are the previous ones from here on
    f_norm_prev = f_norm;
    have_prev = true;
    bool mixed = false;
    if (stored > 0) {
      if (least_squares(kept.data(), stored, m, rhs, work.data())) {
        team.own_rows_by_group([&](std::size_t lo, std::size_t hi) {
          mix(team.bodies(), team.rows(), lo, hi, v, now, rhs, stored);
        });
        mixed = true;
      } else {
        stored = 0, next = 0;
      }
    }
    if (!mixed) team.own_rows([&](std::size_t lo, std::size_t hi) { keep(lo, hi, v, now); });
    if (since_check >= settings.check_every || done >= settings.max_iterations) {
      if (checked()) return res;
      if (res.residual < kStallGain * best) {
        best = res.residual;
        checks_since_best = 0;
      } else if (++checks_since_best >= kStallChecks) {
        plain = kPlainSweeps;
      }
    }
  }
}

}  // namespace granular::anderson_detail
