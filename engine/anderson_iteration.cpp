#include "engine/anderson_iteration.hpp"

#include <cmath>

#include "engine/nlgs_kernel.hpp"

namespace granular::anderson_detail {

void Vectors::resize(std::size_t rows, int memory) {
  dim = 2 * rows;
  x.resize(dim);
  for (int i = 0; i < 2; ++i) {
    g[i].resize(dim);
    f[i].resize(dim);
  }
  dG.resize(dim * std::size_t(memory));
  dF.resize(dim * std::size_t(memory));
}

void load(const SolverRow* rows, std::size_t lo, std::size_t hi, Vectors& v) {
  double* x = v.x.data();
  for (std::size_t k = lo; k < hi; ++k)
    x[2 * k] = rows[k].rn, x[2 * k + 1] = rows[k].rt;
}

void keep(std::size_t lo, std::size_t hi, Vectors& v, int cur) {
  std::copy(v.g[cur].begin() + std::ptrdiff_t(2 * lo), v.g[cur].begin() + std::ptrdiff_t(2 * hi),
            v.x.begin() + std::ptrdiff_t(2 * lo));
}

void measure(const SolverRow* rows, std::size_t lo, std::size_t hi, Vectors& v, const Pass& p,
             double* sums) {
  const std::size_t dim = v.dim;
  const int q = p.q, next = p.next, m = p.memory;
  const double* x = v.x.data();
  double* g = v.g[p.cur].data();
  double* f = v.f[p.cur].data();
  const double* g_prev = v.g[1 - p.cur].data();
  const double* f_prev = v.f[1 - p.cur].data();
  double* cg = v.dG.data() + std::size_t(next) * dim;
  double* cf = v.dF.data() + std::size_t(next) * dim;
  const double* dF = v.dF.data();
  // Local sums (the caller's array may alias nothing, but the compiler cannot know).
  std::array<double, kMaxMemory> dots{}, rhs{};
  double f_norm = 0.0;
  for (std::size_t k = lo; k < hi; ++k) {
    const double g0 = rows[k].rn, g1 = rows[k].rt;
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
      const double* ca = dF + std::size_t(a) * dim;
      const double a0 = a == next ? c0 : ca[i], a1 = a == next ? c1 : ca[i + 1];
      dots[a] += a0 * c0;
      dots[a] += a1 * c1;
      rhs[a] += a0 * f0;
      rhs[a] += a1 * f1;
    }
  }
  sums[0] += f_norm;
  for (int a = 0; a < q; ++a) {
    sums[1 + a] += dots[a];
    sums[1 + m + a] += rhs[a];
  }
}

void mix(SolverBody* bodies, SolverRow* rows, std::size_t lo, std::size_t hi, Vectors& v, int cur,
         const double* gamma, int stored) {
  const std::size_t dim = v.dim;
  const double* g = v.g[cur].data();
  const double* dG = v.dG.data();
  double* x = v.x.data();
  for (std::size_t k = lo; k < hi; ++k) {
    double rn = g[2 * k], rt = g[2 * k + 1];
    for (int a = 0; a < stored; ++a) {
      const double* ca = dG + std::size_t(a) * dim;
      rn -= ca[2 * k] * gamma[a];
      rt -= ca[2 * k + 1] * gamma[a];
    }
    SolverRow& r = rows[k];
    rn = std::max(rn, 0.0);
    const double lim = r.mu * rn;
    rt = std::clamp(rt, -lim, lim);
    const double dn = rn - r.rn, dt = rt - r.rt;
    if (dn != 0.0 || dt != 0.0) {
      nlgs_detail::apply(bodies[r.ba], bodies[r.bb], r, dn, dt);
      r.rn = rn;
      r.rt = rt;
    }
    x[2 * k] = r.rn, x[2 * k + 1] = r.rt;
  }
}

bool least_squares(const double* kept, int stored, int m, double* rhs, double* gram) {
  for (int a = 0; a < stored; ++a)
    for (int b = 0; b < stored; ++b)
      gram[a * m + b] = kept[a * m + b];
  double trace = 0.0;
  for (int a = 0; a < stored; ++a)
    trace += gram[a * m + a];
  for (int a = 0; a < stored; ++a)
    gram[a * m + a] += 1e-12 * trace + 1e-300;
  // Cholesky in place (lower), then the two triangular solves.
  for (int a = 0; a < stored; ++a) {
    for (int b = 0; b <= a; ++b) {
      double s = gram[a * m + b];
      for (int c = 0; c < b; ++c)
        s -= gram[a * m + c] * gram[b * m + c];
      if (a == b) {
        if (!(s > 0.0)) return false;
        gram[a * m + a] = std::sqrt(s);
      } else {
        gram[a * m + b] = s / gram[b * m + b];
      }
    }
  }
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
  return true;
}

}  // namespace granular::anderson_detail
