#include "engine/nlgs_anderson.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "engine/nlgs_kernel.hpp"

namespace granular {

namespace {

using nlgs_detail::visit;

NlgsResult check(const SolverBody* bodies, std::span<const SolverRow> rows,
                 const Settings& settings) {
  nlgs_detail::CheckSums sums;
  nlgs_detail::accumulate_check(bodies, rows.data(), rows.data() + rows.size(), sums);
  return nlgs_detail::finish_check(sums, settings);
}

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
  thread_local std::vector<double> x, g, f, g_prev, f_prev, dG, dF, gram, kept, rhs;
  x.assign(dim, 0.0);
  g.assign(dim, 0.0);
  f.assign(dim, 0.0);
  g_prev.assign(dim, 0.0);
  f_prev.assign(dim, 0.0);
  dG.assign(dim * std::size_t(m), 0.0);
  dF.assign(dim * std::size_t(m), 0.0);
  gram.assign(std::size_t(m) * m, 0.0);
  kept.assign(std::size_t(m) * m, 0.0);
  rhs.assign(std::size_t(m), 0.0);
  int stored = 0, next = 0;  // columns of dG, dF held; where the next one goes
  double f_norm_prev = 0.0;
  bool have_prev = false;
  int done = 0, since_check = 0;
  const double omega = settings.relaxation;
  while (true) {
    for (std::size_t k = 0; k < n; ++k)
      x[2 * k] = row[k].rn, x[2 * k + 1] = row[k].rt;
    for (std::size_t k = 0; k < n; ++k)
      visit(body, row[k], omega);
    for (std::size_t k = n; k-- > 0;)
      visit(body, row[k], omega);
    done += 2;
    since_check += 2;
    double f_norm = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      g[2 * k] = row[k].rn, g[2 * k + 1] = row[k].rt;
      f[2 * k] = g[2 * k] - x[2 * k];
      f[2 * k + 1] = g[2 * k + 1] - x[2 * k + 1];
      f_norm += f[2 * k] * f[2 * k] + f[2 * k + 1] * f[2 * k + 1];
    }
    // The map's residual grew: the extrapolation of the last iterate did not help. The history
    // is dropped, and this iterate is kept as the sweeps left it (no extrapolation).
    const bool restart = have_prev && f_norm > f_norm_prev;
    if (restart) stored = 0, next = 0;
    if (have_prev && !restart) {
      double* cg = dG.data() + std::size_t(next) * dim;
      double* cf = dF.data() + std::size_t(next) * dim;
      for (std::size_t i = 0; i < dim; ++i) {
        cg[i] = g[i] - g_prev[i];
        cf[i] = f[i] - f_prev[i];
      }
      stored = std::min(stored + 1, m);
      // The Gram matrix of dF, kept from one iteration to the next: only the new column's
      // products are computed.
      for (int a = 0; a < stored; ++a) {
        const double* ca = dF.data() + std::size_t(a) * dim;
        double d = 0.0;
        for (std::size_t i = 0; i < dim; ++i)
          d += ca[i] * cf[i];
        kept[a * m + next] = kept[next * m + a] = d;
      }
      next = (next + 1) % m;
    }
    g_prev = g;
    f_prev = f;
    f_norm_prev = f_norm;
    have_prev = true;
    if (stored > 0) {
      const int q = stored;
      for (int a = 0; a < q; ++a) {
        const double* ca = dF.data() + std::size_t(a) * dim;
        double r = 0.0;
        for (std::size_t i = 0; i < dim; ++i)
          r += ca[i] * f[i];
        rhs[a] = r;
        for (int b = 0; b < q; ++b)
          gram[a * m + b] = kept[a * m + b];
      }
      double trace = 0.0;
      for (int a = 0; a < q; ++a)
        trace += gram[a * m + a];
      for (int a = 0; a < q; ++a)
        gram[a * m + a] += 1e-12 * trace + 1e-300;
      // Cholesky in place (lower), then the two triangular solves.
      bool ok = true;
      for (int a = 0; a < q && ok; ++a) {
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
        for (int a = 0; a < q; ++a) {
          double s = rhs[a];
          for (int c = 0; c < a; ++c)
            s -= gram[a * m + c] * rhs[c];
          rhs[a] = s / gram[a * m + a];
        }
        for (int a = q; a-- > 0;) {
          double s = rhs[a];
          for (int c = a + 1; c < q; ++c)
            s -= gram[c * m + a] * rhs[c];
          rhs[a] = s / gram[a * m + a];
        }
        // x_new = g - dG gamma, projected, applied as a change of impulse.
        for (std::size_t k = 0; k < n; ++k) {
          double rn = g[2 * k], rt = g[2 * k + 1];
          for (int a = 0; a < q; ++a) {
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
        }
      } else {
        stored = 0, next = 0;
      }
    }
    if (since_check >= settings.check_every || done >= settings.max_iterations) {
      since_check = 0;
      res = check(body, rows, settings);
      res.iterations = done;
      if (res.converged || done >= settings.max_iterations) return res;
    }
  }
}

}  // namespace granular
