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
  int done = 0;
  while (true) {
    const int block = std::min(settings.check_every, settings.max_iterations - done);
    for (int s = 0; s < block; ++s, ++done) {
      if ((done & 1) == 0) {
        for (std::size_t k = 0; k < n; ++k)
          visit(body, row[k], omega);
      } else {
        for (std::size_t k = n; k-- > 0;)
          visit(body, row[k], omega);
      }
    }
    res = nlgs_detail::check_all(body, rows, settings);
    res.iterations = done;
    if (res.converged || done >= settings.max_iterations) return res;
  }
}

}  // namespace granular
