#include "solver/nlgs.hpp"

#include <algorithm>
#include <cmath>

namespace granular {

namespace {

struct LocalVelocity {
  double n, t;
};

inline LocalVelocity local_velocity(const SolverBody& a, const SolverBody& b, const SolverRow& r) {
  const double dvx = b.vx - a.vx, dvy = b.vy - a.vy;
  // t = perp(n) = (-ny, nx)
  return {dvx * r.nx + dvy * r.ny + b.w * r.bn - a.w * r.an,
          -dvx * r.ny + dvy * r.nx + b.w * r.bt - a.w * r.at};
}

inline void apply(SolverBody& a, SolverBody& b, const SolverRow& r, double dn, double dt) {
  const double px = dn * r.nx - dt * r.ny;
  const double py = dn * r.ny + dt * r.nx;
  b.vx += b.imx * px;
  b.vy += b.imy * py;
  b.w += b.ii * (dn * r.bn + dt * r.bt);
  a.vx -= a.imx * px;
  a.vy -= a.imy * py;
  a.w -= a.ii * (dn * r.an + dt * r.at);
}

// The local problem of row r at the current body velocities, with its own impulse removed.
inline void local_solution(const SolverBody& a, const SolverBody& b, const SolverRow& r, double& rn,
                           double& rt) {
  const LocalVelocity u = local_velocity(a, b, r);
  const double wfn = u.n + r.bias - (r.w.nn * r.rn + r.w.nt * r.rt);
  const double wft = u.t + r.bias_t - (r.w.nt * r.rn + r.w.tt * r.rt);
  solve_coulomb(r.w, r.mu, wfn, wft, rn, rt);
}

inline void visit(SolverBody* bodies, SolverRow& r, double omega) {
  SolverBody& a = bodies[r.ba];
  SolverBody& b = bodies[r.bb];
  double rn, rt;
  local_solution(a, b, r, rn, rt);
  if (omega != 1.0) {
    rn = omega * rn + (1.0 - omega) * r.rn;
    rt = omega * rt + (1.0 - omega) * r.rt;
  }
  const double dn = rn - r.rn, dt = rt - r.rt;
  r.rn = rn;
  r.rt = rt;
  apply(a, b, r, dn, dt);
}

NlgsResult check(const SolverBody* bodies, std::span<const SolverRow> rows,
                 const Settings& settings) {
  double sum_dv2 = 0.0, sum_wr2 = 0.0, sum_dvr2 = 0.0, sum_wrr = 0.0, sum_rdv = 0.0;
  double max_dv2 = 0.0, max_dvr2 = 0.0;
  int n = 0;
  for (const SolverRow& r : rows) {
    double tn, tt;
    local_solution(bodies[r.ba], bodies[r.bb], r, tn, tt);
    const double mn = 0.5 * (r.rn + tn), mt = 0.5 * (r.rt + tt);
    if (mn == 0.0 && mt == 0.0) continue;
    ++n;
    const double wrn = r.w.nn * r.rn + r.w.nt * r.rt, wrt = r.w.nt * r.rn + r.w.tt * r.rt;
    const double wsn = r.w.nn * tn + r.w.nt * tt, wst = r.w.nt * tn + r.w.tt * tt;
    const double dvn = wrn - wsn, dvt = wrt - wst;
    const double dv2 = dvn * dvn + dvt * dvt;
    const double dvr2 = dv2 * (mn * mn + mt * mt);
    sum_dv2 += dv2;
    sum_dvr2 += dvr2;
    max_dv2 = std::max(max_dv2, dv2);
    max_dvr2 = std::max(max_dvr2, dvr2);
    sum_wr2 += 0.5 * (wrn * wrn + wrt * wrt + wsn * wsn + wst * wst);
    sum_wrr += 0.5 * (wrn * r.rn + wrt * r.rt + wsn * tn + wst * tt);
    sum_rdv += mn * dvn + mt * dvt;
  }
  NlgsResult res;
  res.checked_contacts = n;
  if (n == 0 || sum_wr2 <= 0.0 || sum_wrr <= 0.0) {
    res.converged = true;  // no reaction anywhere, and none wanted
    return res;
  }
  const double tol = settings.tolerance;
  const double quad_wr = std::sqrt(sum_wr2 / n);
  const double mean_wrr = sum_wrr / n;
  const bool maxm = settings.norm == ConvergenceNorm::Maxm;
  const double dv = maxm ? std::sqrt(max_dv2) : std::sqrt(sum_dv2 / n);
  const double dvr = maxm ? std::sqrt(max_dvr2) : std::sqrt(sum_dvr2 / n);
  res.quad_dv = dv / (quad_wr * tol);
  res.quad_dvr = dvr / (mean_wrr * tol);
  res.mean_dvor = sum_rdv / (sum_wrr * tol);
  const double worst = std::max({std::abs(res.mean_dvor), res.quad_dv, res.quad_dvr});
  res.residual = worst * tol;
  res.converged = worst < 1.0;  // false for NaN too
  return res;
}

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
    res = check(body, rows, settings);
    res.iterations = done;
    if (res.converged || done >= settings.max_iterations) return res;
  }
}

}  // namespace granular
