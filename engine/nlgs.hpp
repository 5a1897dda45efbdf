// Nonlinear Gauss-Seidel (NLGS) on the contact impulses of one Moreau-Jean step.
//
// Each contact is visited in turn: its local velocity is read from the current body velocities,
// its own current impulse is taken out, the exact local Coulomb problem is solved
// (local_coulomb.hpp), and the body velocities are updated by the change of impulse. Sweeps go
// forward and backward alternately (symmetric Gauss-Seidel), in a fixed order, so a step is
// deterministic.
//
// The blocked schedule of the serial solves (Settings::sweep_block_rows, docs/performance.md,
// "Engine"). On one thread a visit costs 9-10 ns while the rows and bodies a sweep touches fit
// in the core's cache (up to about 9 000 rows here), and 19 ns at 23 000 rows, where every
// visit waits for memory. So a solve with more rows than a block cuts them into near-equal
// consecutive blocks of at most sweep_block_rows, and a sweep takes each block forward and
// then backward before the next one: the second pass over a block finds its rows and bodies in
// cache. The blocks go in ascending order on a forward sweep and in descending order on a
// backward one, so two sweeps make a symmetric pair, as without blocks. Every row is visited
// twice per blocked sweep, and the sweeps reported (NlgsResult::iterations,
// Settings::max_iterations) count row passes: a blocked sweep is two of them. The check comes
// after at least check_every passes, rounded up to whole sweeps (for the Anderson solve, to
// whole maps: four passes blocked). The local problems and the convergence check are the
// same; only the order of the visits differs, so the impulses agree with the unblocked ones
// within the tolerance. A solve with no more rows than a block sweeps exactly as without
// blocks.
//
// Unknowns and the gap term. Detection runs at the mid-step configuration q_m = q + (1 - theta)
// dt v_start (world.hpp) and the step ends at q_m + theta dt v_end, so the gap at the end of
// the step is g + theta dt un(end). The Signorini condition is written on
//   wn = un(end of step) + max(0, g) / (theta dt)
// A contact that is open (g > 0) may close during the step, exactly to zero, but not beyond;
// a closed one (g <= 0) is held by the velocity condition un >= 0 (perfectly inelastic, no
// restitution, no push-out of an existing overlap, so no energy is injected).
//
// Convergence check (after every `check_every` sweeps; LMGC90's NLGS check). One extra pass
// computes, for every contact a, the local solution r~ it would take now, without applying it.
// With dV = W (r - r~), R = (r + r~) / 2 and sums over the contacts with R != 0 (n of them):
//   QuadWR   = sqrt( sum 1/2 (|W r|^2 + |W r~|^2) / n )
//   QuadDV   = sqrt( sum |dV|^2 / n ) / (QuadWR tol)
//   MeanWRR  = sum 1/2 (W r . r + W r~ . r~) / n
//   QuadDVR  = sqrt( sum |dV|^2 |R|^2 / n ) / (MeanWRR tol)
//   MeanDVoR = sum R . dV / (n MeanWRR tol)
// "Quad" has converged when |MeanDVoR|, QuadDV and QuadDVR are all below 1. "Maxm" replaces
// the two root-mean-squares of dV and |dV||R| by their maxima. The reported residual is
// max(|MeanDVoR|, QuadDV, QuadDVR) * tol, so it reads directly against the tolerance.
#pragma once

#include <cstdint>
#include <span>

#include "engine/local_coulomb.hpp"
#include "engine/settings.hpp"

namespace granular {

// A body as the sweep sees it: velocity and inverse mass per axis (0 on an imposed axis).
struct SolverBody {
  double vx, vy, w;
  double imx, imy, ii;
};

// A contact as the sweep sees it. Tangent t = perp(n). The arm terms are cross(p, n) and
// cross(p, t) with p the contact point relative to each body's centre of mass. 128 bytes,
// aligned on two cache lines, so a visit never touches a third line (the sweep is bound by the
// memory traffic of its rows and bodies at 10 000 grains: docs/performance.md, "Engine").
struct alignas(64) SolverRow {
  std::uint32_t ba, bb;
  double nx, ny;
  double an, at, bn, bt;
  Delassus w;
  double mu;
  double bias;    // the gap term above, plus any imposed relative normal velocity
  double bias_t;  // imposed relative tangential velocity (a changing period's image motion)
  double rn, rt;
};
static_assert(sizeof(SolverRow) == 128, "a solver row is two cache lines");

struct NlgsResult {
  int iterations = 0;
  bool converged = false;
  double quad_dv = 0.0, quad_dvr = 0.0, mean_dvor = 0.0;
  double residual = 0.0;
  int checked_contacts = 0;  // contacts with R != 0 in the last check
};

// Fills in the Delassus block of a row from its geometry and the bodies' inverse masses.
void assemble_delassus(std::span<const SolverBody> bodies, SolverRow& row);

// Adds each row's impulse to the body velocities (the warm start).
void apply_impulses(std::span<SolverBody> bodies, std::span<const SolverRow> rows);

NlgsResult solve_nlgs(std::span<SolverBody> bodies, std::span<SolverRow> rows,
                      const Settings& settings);

}  // namespace granular
