#include "engine/nlgs.hpp"

#include <algorithm>

#include "engine/nlgs_kernel.hpp"

namespace granular {

namespace {

using nlgs_detail::apply;
using nlgs_detail::visit;

}  // namespace

void assemble_delassus(std::span<const SolverBody> bodies, SolverRow& r) {
  const double nx = r.nx, ny = r.ny, tx = -ny, ty = nx;
  double nn = 0.0, nt = 0.0, tt = 0.0;
  auto add = [&](const SolverBody& body, double cn, double ct) {
    nn += body.imx * nx * nx + body.imy * ny * ny + body.ii * cn * cn;
    nt += body.imx * nx * tx + body.imy * ny * ty + body.ii * cn * ct;
    tt += body.imx * tx * tx + body.imy * ty * ty + body.ii * ct * ct;
  };
  add(bodies[r.ba], r.an, r.at);
  add(bodies[r.bb], r.bn, r.bt);
  r.w = make_delassus(nn, nt, tt);
}

void apply_impulses(std::span<SolverBody> bodies, std::span<const SolverRow> rows) {
  for (const SolverRow& r : rows) {
    if (r.rn == 0.0 && r.rt == 0.0) continue;
    apply(bodies[r.ba], bodies[r.bb], r, r.rn, r.rt);
  }
}

namespace nlgs_detail {

[[gnu::noinline]] void sweep(SolverBody* bodies, SolverRow* rows, std::size_t begin,
                             std::size_t end, bool forward, double omega) {
  if (forward) {
    for (std::size_t k = begin; k < end; ++k)
      visit(bodies, rows[k], omega);
  } else {
    for (std::size_t k = end; k-- > begin;)
      visit(bodies, rows[k], omega);
  }
}

void blocked_sweep(SolverBody* bodies, SolverRow* rows, std::size_t begin, std::size_t end,
                   bool forward, double omega, std::size_t block) {
  const std::size_t size = end - begin;
  const std::size_t blocks = std::max<std::size_t>(1, (size + block - 1) / block);
  // Block i is [begin + size i / blocks, begin + size (i + 1) / blocks).
  for (std::size_t j = 0; j < blocks; ++j) {
    const std::size_t i = forward ? j : blocks - 1 - j;
    const std::size_t lo = begin + size * i / blocks, hi = begin + size * (i + 1) / blocks;
    sweep(bodies, rows, lo, hi, true, omega);
    sweep(bodies, rows, lo, hi, false, omega);
  }
}

}  // namespace nlgs_detail

NlgsResult solve_nlgs(std::span<SolverBody> bodies, std::span<SolverRow> rows,
                      const Settings& settings) {
  NlgsResult res;
  if (rows.empty()) {
    res.converged = true;
    return res;
  }
  SolverBody* body = bodies.data();
  SolverRow* row = rows.data();
  const std::size_t n = rows.size();
  const double omega = settings.relaxation;
  const bool blocked = nlgs_detail::sweeps_blocked(n, settings);
  const auto block = static_cast<std::size_t>(settings.sweep_block_rows);
  int done = 0;    // row passes
  int sweeps = 0;  // sweeps taken: even ones go forward, odd ones backward
  while (true) {
    for (int since = 0; since < settings.check_every && done < settings.max_iterations; ++sweeps) {
      const bool forward = (sweeps & 1) == 0;
      // A blocked sweep is two passes; under the cap, a last single pass is an unblocked one.
      if (blocked && settings.max_iterations - done >= 2) {
        nlgs_detail::blocked_sweep(body, row, 0, n, forward, omega, block);
        done += 2, since += 2;
      } else {
        nlgs_detail::sweep(body, row, 0, n, forward, omega);
        done += 1, since += 1;
      }
    }
    res = nlgs_detail::check_all(body, rows, settings);
    res.iterations = done;
    if (res.converged || done >= settings.max_iterations) return res;
  }
}

}  // namespace granular
