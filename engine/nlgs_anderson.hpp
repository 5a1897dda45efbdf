// Anderson acceleration of the NLGS (nlgs.hpp): the same sweeps, the same local solutions,
// the same convergence check, far fewer sweeps on large packings (docs/performance.md,
// "Contact solve").
//
// Why. The symmetric Gauss-Seidel sweep removes the error of one contact at a time, so an
// error spread along a force chain across the sample (the load a grain 40 grains away needs)
// decays slowly: NLGS needs 2 000-3 600 sweeps a step on dense sheared packings of 1 000-4 000
// elongated grains, growing with the sample. The sweep is a fixed-point map x -> G(x) on the
// impulses; Anderson acceleration (type II, Walker & Ni 2011) extrapolates from its last few
// iterates to the point where their residuals f = G(x) - x would cancel, which captures exactly
// those slow, smooth modes.
//
// The iteration. G = one forward and one backward sweep (the symmetric pair, so G is the same
// map at every iteration). With f_k = G(x_k) - x_k and the differences dG, dF of the last m
// iterates (m = Settings::anderson_memory), gamma minimises |f_k - dF gamma| (normal equations
// with a tiny ridge, Cholesky), and x_{k+1} = G(x_k) - dG gamma, projected on each contact's
// cone (rn >= 0, |rt| <= mu rn). The body velocities follow by applying the change of impulse
// of each contact, so they stay consistent with x. When the residual |f| grows, the history is
// dropped and G(x_k) kept as it is: without that restart the count per step grew tenfold on a
// few hard steps. Restarts do not rule out a cycle, so when ten checks in a row do not lower the
// step's best residual by 10 %, 100 plain symmetric sweeps break it and the acceleration starts
// again (nlgs_anderson.cpp records what that was measured against). The convergence check is the
// NLGS one (nlgs.hpp), every check_every sweeps; the sweeps reported count both sweeps of each G.
//
// Measured (bench/solver_variants.cpp, dense sheared packings of elongated grains, tolerance
// 1.666e-4, one thread): 1 000 grains 2 904 -> 237 sweeps per step, 4 000 grains 3 582 -> 348.
// The forces of one step differ from a reference solve (tolerance / 1000) by about as much as
// NLGS's do (4.7 % against 5.4 % RMS at 1 000 grains, 4.2 % against 4.0 % at 4 000): the
// criterion, not the method, sets the accuracy.
//
// Tried and not kept: a pseudo-random contact order every sweep ("quick scramble", as LMGC90
// does) took 8-16 % fewer sweeps but each sweep cost twice as much (scattered memory access);
// keeping the history when the residual grows by up to 1.5 or 3 times (more steps with
// thousands of sweeps); memories 3, 8 and 10 (within noise of 5 at 4 000 grains). The warm
// start at 0.9 instead of 1 changed the count by less than the step-to-step spread.
//
// Settings::hot_row_fraction > 0 adds sweeps over the rows that still change to the map
// (hot_rows.hpp; on several threads, within each thread's strip).
//
// Deterministic: serial in a fixed order here; on several threads (World::set_threads) the same
// iteration runs over the partitioned sweep (nlgs_partitioned.hpp), deterministic for a given
// thread count. The iteration itself is in anderson_iteration.hpp.
#pragma once

#include <span>

#include "engine/nlgs.hpp"

namespace granular {

NlgsResult solve_nlgs_anderson(std::span<SolverBody> bodies, std::span<SolverRow> rows,
                               const Settings& settings);

}  // namespace granular
