#include "engine/nlgs_anderson.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "engine/nlgs_kernel.hpp"

namespace granular {

namespace {

using nlgs_detail::visit;

// A stall: kStallChecks checks in a row without lowering the best residual of the step by the
// factor kStallGain. Then kPlainSweeps plain symmetric sweeps, and the acceleration starts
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
constexpr int kStallChecks = 10;
constexpr double kStallGain = 0.9;
constexpr int kPlainSweeps = 100;

}  // namespace

NlgsResult solve_nlgs_anderson(std::span<SolverBody> bodies, std::span<SolverRow> rows,
                               const Settings& settings) {
  if (rows.empty()) {
    NlgsResult none;
    none.converged = true;
    return none;
  }
  SolverBody* body = bodies.data();
  NlgsResult res;
  const std::size_t n = rows.size(), dim = 2 * n;
  const int m = settings.anderson_memory;
  SolverRow* row = rows.data();
  // Scratch kept per thread between steps, so a step allocates nothing once sizes settle.
  // x: the iterate the sweeps start from; g, f: G(x) and G(x) - x; *_prev: the previous ones;
  // dG, dF: m columns of differences (a ring); kept: their Gram matrix; gram: its factor.
  thread_local std::vector<double> x, g, f, g_prev, f_prev, dG, dF, gram, kept, rhs, dots;
  x.resize(dim);
  g.resize(dim);
  f.resize(dim);
  g_prev.resize(dim);
  f_prev.resize(dim);
  dG.resize(dim * std::size_t(m));
  dF.resize(dim * std::size_t(m));
  gram.assign(std::size_t(m) * m, 0.0);
  kept.assign(std::size_t(m) * m, 0.0);
  rhs.assign(std::size_t(m), 0.0);
  dots.assign(std::size_t(m), 0.0);
  for (std::size_t k = 0; k < n; ++k)
    x[2 * k] = row[k].rn, x[2 * k + 1] = row[k].rt;
  int stored = 0, next = 0;  // columns of dG, dF held; where the next one goes
  double f_norm_prev = 0.0;
  bool have_prev = false;
  int done = 0, since_check = 0;
  double best = std::numeric_limits<double>::infinity();
  int checks_since_best = 0;
  int plain = 0;  // after a stall: plain symmetric sweeps left before the acceleration resumes
  const double omega = settings.relaxation;
  while (true) {
    if (settings.max_iterations - done == 1) {
      // One sweep left under the cap: take it plainly, so a step never exceeds the cap.
      for (std::size_t k = 0; k < n; ++k)
        visit(body, row[k], omega);
      res = nlgs_detail::check_all(body, rows, settings);
      res.iterations = ++done;
      return res;
    }
    for (std::size_t k = 0; k < n; ++k)
      visit(body, row[k], omega);
    for (std::size_t k = n; k-- > 0;)
      visit(body, row[k], omega);
    done += 2;
    since_check += 2;
    if (plain > 0) {
      plain -= 2;
      if (since_check >= settings.check_every || done >= settings.max_iterations) {
        since_check = 0;
        res = nlgs_detail::check_all(body, rows, settings);
        res.iterations = done;
        if (res.converged || done >= settings.max_iterations) return res;
      }
      if (plain <= 0) {
        for (std::size_t k = 0; k < n; ++k)
          x[2 * k] = row[k].rn, x[2 * k + 1] = row[k].rt;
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
    const int q = have_prev ? std::min(stored + 1, m) : 0;  // columns once this one is in
    double* cg = dG.data() + std::size_t(next) * dim;
    double* cf = dF.data() + std::size_t(next) * dim;
    std::fill(dots.begin(), dots.begin() + q, 0.0);
    std::fill(rhs.begin(), rhs.begin() + q, 0.0);
    double f_norm = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const double g0 = row[k].rn, g1 = row[k].rt;
      const std::size_t i = 2 * k;
      const double f0 = g0 - x[i], f1 = g1 - x[i + 1];
      g[i] = g0, g[i + 1] = g1;
      f[i] = f0, f[i + 1] = f1;
      f_norm += f0 * f0 + f1 * f1;
      if (q == 0) continue;
      const double c0 = f0 - f_prev[i], c1 = f1 - f_prev[i + 1];
      cg[i] = g0 - g_prev[i], cg[i + 1] = g1 - g_prev[i + 1];
      cf[i] = c0, cf[i + 1] = c1;
      for (int a = 0; a < q; ++a) {
        const double* ca = dF.data() + std::size_t(a) * dim;
        const double a0 = a == next ? c0 : ca[i], a1 = a == next ? c1 : ca[i + 1];
        dots[a] += a0 * c0;
        dots[a] += a1 * c1;
        rhs[a] += a0 * f0;
        rhs[a] += a1 * f1;
      }
    }
    // The map's residual grew: the extrapolation of the last iterate did not help. The history
    // is dropped, and this iterate is kept as the sweeps left it (no extrapolation).
    const bool restart = have_prev && f_norm > f_norm_prev;
    if (restart) {
      stored = 0, next = 0;
    } else if (q > 0) {
      stored = q;
      for (int a = 0; a < q; ++a)
        kept[a * m + next] = kept[next * m + a] = dots[a];
      next = (next + 1) % m;
    }
    std::swap(g_prev, g);  // g_prev is now G(x), f_prev its residual
    std::swap(f_prev, f);
    f_norm_prev = f_norm;
    have_prev = true;
    bool mixed = false;
    if (stored > 0) {
      for (int a = 0; a < stored; ++a)
        for (int b = 0; b < stored; ++b)
          gram[a * m + b] = kept[a * m + b];
      double trace = 0.0;
      for (int a = 0; a < stored; ++a)
        trace += gram[a * m + a];
      for (int a = 0; a < stored; ++a)
        gram[a * m + a] += 1e-12 * trace + 1e-300;
      // Cholesky in place (lower), then the two triangular solves.
      bool ok = true;
      for (int a = 0; a < stored && ok; ++a) {
        for (int b = 0; b <= a; ++b) {
          double s = gram[a * m + b];
          for (int c = 0; c < b; ++c)
            s -= gram[a * m + c] * gram[b * m + c];
          if (a == b) {
            if (!(s > 0.0))
              ok = false;
            else
              gram[a * m + a] = std::sqrt(s);
          } else {
            gram[a * m + b] = s / gram[b * m + b];
          }
        }
      }
      if (ok) {
        for (int a = 0; a < stored; ++a) {
          double s = rhs[a];
          for (int c = 0; c < a; ++c)
            s -= gram[a * m + c] * rhs[c];
          rhs[a] = s / gram[a * m + a];
        }
        for (int a = stored; a-- > 0;) {
          double s = rhs[a];
          for (int c = a + 1; c < stored; ++c)
            s -= gram[c * m + a] * rhs[c];
          rhs[a] = s / gram[a * m + a];
        }
        // x_new = G(x) - dG gamma, projected, applied as a change of impulse.
        for (std::size_t k = 0; k < n; ++k) {
          double rn = g_prev[2 * k], rt = g_prev[2 * k + 1];
          for (int a = 0; a < stored; ++a) {
            const double* ca = dG.data() + std::size_t(a) * dim;
            rn -= ca[2 * k] * rhs[a];
            rt -= ca[2 * k + 1] * rhs[a];
          }
          SolverRow& r = row[k];
          rn = std::max(rn, 0.0);
          const double lim = r.mu * rn;
          rt = std::clamp(rt, -lim, lim);
          const double dn = rn - r.rn, dt = rt - r.rt;
          if (dn != 0.0 || dt != 0.0) {
            nlgs_detail::apply(body[r.ba], body[r.bb], r, dn, dt);
            r.rn = rn;
            r.rt = rt;
          }
          x[2 * k] = r.rn, x[2 * k + 1] = r.rt;
        }
        mixed = true;
      } else {
        stored = 0, next = 0;
      }
    }
    if (!mixed) std::copy(g_prev.begin(), g_prev.end(), x.begin());  // x = G(x) as it stands
    if (since_check >= settings.check_every || done >= settings.max_iterations) {
      since_check = 0;
      res = nlgs_detail::check_all(body, rows, settings);
      res.iterations = done;
      if (res.converged || done >= settings.max_iterations) return res;
      if (res.residual < kStallGain * best) {
        best = res.residual;
        checks_since_best = 0;
      } else if (++checks_since_best >= kStallChecks) {
        plain = kPlainSweeps;
      }
    }
  }
}

}  // namespace granular
