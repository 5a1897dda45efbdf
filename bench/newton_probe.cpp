// A semismooth Newton solve of the contact problem of a step, set against the accelerated NLGS
// on exactly the problems the study's solve meets (World::capture_solve_input):
//
//   ./build/bench/newton_probe --grains 1000 --steps 5
//
// The packing (bench/dense_packing.hpp) is stepped with the study's solve; at each of --steps
// steps the input of its solve (free velocities with the warm start applied, and the rows) is
// copied and solved again three ways from the same warm start, on one thread:
//   - the accelerated NLGS at the tolerance (the study's solve, engine/nlgs_anderson.hpp);
//   - Newton's method on Alart and Curnier's equations (below), stopped by the same check;
//   - a tight reference (the accelerated NLGS at tolerance / 1000), against which both sets of
//     impulses are measured ("force err": RMS of the differences over the RMS impulse).
//
// Alart-Curnier, per contact, with rho = 1 / Wnn and w = W r + wf the local velocity:
//   Phi_n = rn - max(0, rn - rho wn)
//   Phi_t = rt - proj_[-mu tn, mu tn](rt - rho wt),   tn = max(0, rn - rho wn)
// Phi = 0 is exactly Signorini-Coulomb. Each iteration solves K dr = -Phi with K a generalised
// Jacobian: an open contact's rows are the identity (dr = -r), a closed one's normal row is
// rho W_n., its tangential row rho W_t. when sticking, e_t - s mu e_n + s mu rho W_n. when
// sliding in direction s. W = H^T M^-1 H is assembled once per problem as a sparse matrix;
// K is factorised by Eigen's SparseLU (COLAMD ordering). A proximal term eps on the diagonal of
// the closed rows keeps K invertible where the contacts outnumber the degrees of freedom (a
// hyperstatic packing: W is then singular). The step length backtracks on |Phi|^2 (Armijo).
// The check is the NLGS one (engine/nlgs.hpp) on impulses and velocities kept consistent.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <Eigen/Sparse>
#include <Eigen/SparseLU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "bench/dense_packing.hpp"
#include "bench/impulse_error.hpp"
#include "engine/nlgs_anderson.hpp"
#include "engine/nlgs_kernel.hpp"

using namespace granular;
using granular::bench::impulse_error;

namespace {

using Clock = std::chrono::steady_clock;
using SpMat = Eigen::SparseMatrix<double>;
using SpRow = Eigen::SparseMatrix<double, Eigen::RowMajor>;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// H^T (2 rows per contact: normal, tangent) over 3 columns per body, and M^-1 per column.
void contact_jacobian(const World::SolveInput& p, SpMat& jt, Eigen::VectorXd& minv) {
  const std::size_t nb = p.bodies.size(), m = p.rows.size();
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(12 * m);
  for (std::size_t k = 0; k < m; ++k) {
    const SolverRow& r = p.rows[k];
    const int n = int(2 * k), a = int(3 * r.ba), b = int(3 * r.bb);
    // w_n = (vb - va).n + wb bn - wa an;  w_t = (vb - va).t + wb bt - wa at, t = (-ny, nx).
    t.emplace_back(n, b, r.nx), t.emplace_back(n, b + 1, r.ny), t.emplace_back(n, b + 2, r.bn);
    t.emplace_back(n, a, -r.nx), t.emplace_back(n, a + 1, -r.ny), t.emplace_back(n, a + 2, -r.an);
    t.emplace_back(n + 1, b, -r.ny), t.emplace_back(n + 1, b + 1, r.nx);
    t.emplace_back(n + 1, b + 2, r.bt);
    t.emplace_back(n + 1, a, r.ny), t.emplace_back(n + 1, a + 1, -r.nx);
    t.emplace_back(n + 1, a + 2, -r.at);
  }
  jt.resize(int(2 * m), int(3 * nb));
  jt.setFromTriplets(t.begin(), t.end());
  minv.resize(int(3 * nb));
  for (std::size_t i = 0; i < nb; ++i) {
    minv[int(3 * i)] = p.bodies[i].imx;
    minv[int(3 * i + 1)] = p.bodies[i].imy;
    minv[int(3 * i + 2)] = p.bodies[i].ii;
  }
}

// Kinds of a contact at the current iterate, for the Jacobian.
enum : unsigned char { kOpen, kStick, kSlipPos, kSlipNeg };

// Phi at impulses r and body velocities v (3 per body); the contacts' kinds; |Phi|^2.
double alart_curnier(const World::SolveInput& p, const Eigen::VectorXd& r, const Eigen::VectorXd& v,
                     Eigen::VectorXd& phi, std::vector<unsigned char>& kind) {
  const std::size_t m = p.rows.size();
  double sum = 0.0;
  for (std::size_t k = 0; k < m; ++k) {
    const SolverRow& row = p.rows[k];
    const int a = int(3 * row.ba), b = int(3 * row.bb);
    const double dvx = v[b] - v[a], dvy = v[b + 1] - v[a + 1];
    const double wn =
        dvx * row.nx + dvy * row.ny + v[b + 2] * row.bn - v[a + 2] * row.an + row.bias;
    const double wt =
        -dvx * row.ny + dvy * row.nx + v[b + 2] * row.bt - v[a + 2] * row.at + row.bias_t;
    const double rho = 1.0 / row.w.nn;
    const double rn = r[int(2 * k)], rt = r[int(2 * k + 1)];
    const double tn = rn - rho * wn;
    double pn = 0.0, pt = 0.0;
    if (tn <= 0.0) {
      kind[k] = kOpen;
    } else {
      pn = tn;
      const double lim = row.mu * tn, tt = rt - rho * wt;
      if (std::abs(tt) <= lim) {
        kind[k] = kStick;
        pt = tt;
      } else {
        kind[k] = tt > 0.0 ? kSlipPos : kSlipNeg;
        pt = tt > 0.0 ? lim : -lim;
      }
    }
    phi[int(2 * k)] = rn - pn;
    phi[int(2 * k + 1)] = rt - pt;
    sum += phi[int(2 * k)] * phi[int(2 * k)] + phi[int(2 * k + 1)] * phi[int(2 * k + 1)];
  }
  return sum;
}

struct NewtonResult {
  int iterations = 0, line_search_cuts = 0;
  bool converged = false;
  double residual = 0.0;
  double assemble_s = 0.0, factor_s = 0.0, solve_s = 0.0, other_s = 0.0, total_s = 0.0;
  double nnz_k = 0.0, nnz_lu = 0.0;
};

// Newton from the problem's warm start; on return p's bodies and rows hold the last iterate.
NewtonResult solve_newton(World::SolveInput& p, const Settings& settings, int max_iterations,
                          double eps) {
  NewtonResult res;
  const Clock::time_point t0 = Clock::now();
  const std::size_t m = p.rows.size(), nb = p.bodies.size();
  SpMat jt;
  Eigen::VectorXd minv;
  contact_jacobian(p, jt, minv);
  const SpMat hm = minv.asDiagonal() * SpMat(jt.transpose());  // M^-1 H, 3 nb x 2 m
  const SpRow w = SpRow(jt * hm);                              // W = H^T M^-1 H
  Eigen::VectorXd r(int(2 * m)), v(int(3 * nb)), phi(int(2 * m)), dr, dv, rt, vt, phit(int(2 * m));
  for (std::size_t k = 0; k < m; ++k)
    r[int(2 * k)] = p.rows[k].rn, r[int(2 * k + 1)] = p.rows[k].rt;
  for (std::size_t i = 0; i < nb; ++i) {
    v[int(3 * i)] = p.bodies[i].vx;
    v[int(3 * i + 1)] = p.bodies[i].vy;
    v[int(3 * i + 2)] = p.bodies[i].w;
  }
  std::vector<unsigned char> kind(m), kind_t(m);
  double theta = alart_curnier(p, r, v, phi, kind);
  res.other_s += seconds_since(t0);
  const auto write_back = [&] {
    for (std::size_t k = 0; k < m; ++k)
      p.rows[k].rn = r[int(2 * k)], p.rows[k].rt = r[int(2 * k + 1)];
    for (std::size_t i = 0; i < nb; ++i) {
      p.bodies[i].vx = v[int(3 * i)];
      p.bodies[i].vy = v[int(3 * i + 1)];
      p.bodies[i].w = v[int(3 * i + 2)];
    }
  };
  std::vector<Eigen::Triplet<double>> trip;
  Eigen::SparseLU<SpMat, Eigen::COLAMDOrdering<int>> lu;
  while (res.iterations < max_iterations) {
    Clock::time_point t = Clock::now();
    trip.clear();
    for (std::size_t k = 0; k < m; ++k) {
      const int n = int(2 * k);
      const double rho = 1.0 / p.rows[k].w.nn, smu = p.rows[k].mu * rho;
      if (kind[k] == kOpen) {
        trip.emplace_back(n, n, 1.0), trip.emplace_back(n + 1, n + 1, 1.0);
        continue;
      }
      for (SpRow::InnerIterator it(w, n); it; ++it)
        trip.emplace_back(n, int(it.col()), rho * it.value());
      trip.emplace_back(n, n, eps);
      if (kind[k] == kStick) {
        for (SpRow::InnerIterator it(w, n + 1); it; ++it)
          trip.emplace_back(n + 1, int(it.col()), rho * it.value());
        trip.emplace_back(n + 1, n + 1, eps);
      } else {
        const double s = kind[k] == kSlipPos ? 1.0 : -1.0;
        for (SpRow::InnerIterator it(w, n); it; ++it)
          trip.emplace_back(n + 1, int(it.col()), s * smu * it.value());
        trip.emplace_back(n + 1, n + 1, 1.0);
        trip.emplace_back(n + 1, n, -s * p.rows[k].mu);
      }
    }
    SpMat kmat(int(2 * m), int(2 * m));
    kmat.setFromTriplets(trip.begin(), trip.end());
    res.nnz_k = double(kmat.nonZeros());
    res.assemble_s += seconds_since(t);
    t = Clock::now();
    lu.analyzePattern(kmat);
    lu.factorize(kmat);
    res.factor_s += seconds_since(t);
    if (lu.info() != Eigen::Success) {
      spdlog::warn("newton: the factorisation failed at iteration {}", res.iterations);
      break;
    }
    res.nnz_lu = double(lu.nnzL() + lu.nnzU());
    t = Clock::now();
    dr = lu.solve(-phi);
    res.solve_s += seconds_since(t);
    t = Clock::now();
    dv = hm * dr;
    // Backtracking on |Phi|^2: the full step first, halved until Armijo's decrease holds.
    double alpha = 1.0, theta_t = 0.0;
    for (int cut = 0;; ++cut) {
      rt = r + alpha * dr;
      vt = v + alpha * dv;
      theta_t = alart_curnier(p, rt, vt, phit, kind_t);
      if (theta_t <= (1.0 - 1e-4 * alpha) * theta || cut == 30) break;
      alpha *= 0.5;
      ++res.line_search_cuts;
    }
    r.swap(rt), v.swap(vt), phi.swap(phit), kind.swap(kind_t);
    theta = theta_t;
    ++res.iterations;
    write_back();
    const NlgsResult check = nlgs_detail::check_all(p.bodies.data(), p.rows, settings);
    res.other_s += seconds_since(t);
    res.residual = check.residual;
    if (check.converged) {
      res.converged = true;
      break;
    }
  }
  res.total_s = seconds_since(t0);
  return res;
}

// The largest violation of the cone, over the largest normal impulse.
double cone_violation(const World::SolveInput& p) {
  double worst = 0.0, top = 0.0;
  for (const SolverRow& r : p.rows) {
    worst = std::max({worst, -r.rn, std::abs(r.rt) - r.mu * std::max(r.rn, 0.0)});
    top = std::max(top, r.rn);
  }
  return top > 0.0 ? worst / top : 0.0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Newton's method against the accelerated NLGS on a step's contact problem"};
  int grains = 1000, steps = 5, skip = 0, max_newton = 50;
  double lambda_max = 5.0, eps = 1e-3;
  app.add_option("--grains", grains, "Grains of the packing")
      ->check(CLI::Range(10, 1000000))
      ->capture_default_str();
  app.add_option("--lambda-max", lambda_max, "Largest elongation (1: disks)")
      ->check(CLI::Range(1.0, 20.0))
      ->capture_default_str();
  app.add_option("--steps", steps, "Steps whose problems are solved")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--skip", skip, "Steps taken first, not solved again")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--newton-cap", max_newton, "Newton iterations at most")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--eps", eps, "Proximal term on the closed rows (relative to rho Wnn = 1)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  double finish_from = 0.0;
  app.add_option("--finish-from", finish_from,
                 "Start Newton from the accelerated NLGS stopped at this many times the "
                 "tolerance (0: from the warm start)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  BoxScene scene = bench::dense_sheared_packing({grains, 0.5, lambda_max});
  World& world = scene.world;
  Settings s = world.settings();
  s.solver = ContactSolver::Anderson;
  world.set_settings(s);
  for (int k = 0; k < skip; ++k)
    world.step();
  World::SolveInput input;
  world.capture_solve_input(&input);
  std::printf("%d grains, lambda up to %g, tolerance %g, eps %g\n", grains, lambda_max, s.tolerance,
              eps);
  std::printf("%5s %7s | %8s %9s %9s | %6s %4s %5s %9s %9s %9s %9s %9s %9s | %9s\n", "step", "rows",
              "AA pass", "AA s", "AA err", "newton", "conv", "cuts", "s", "factor s", "nnz K",
              "nnz LU", "err", "residual", "cone viol");
  for (int k = 0; k < steps; ++k) {
    world.step();  // the study's own step; its solve's input is in `input`
    World::SolveInput reference = input, accelerated = input, newton = input;
    Settings tight = s;
    tight.tolerance = s.tolerance / 1000.0;
    tight.max_iterations = 1000000;
    solve_nlgs_anderson(reference.bodies, reference.rows, tight);
    Clock::time_point t = Clock::now();
    const NlgsResult aa = solve_nlgs_anderson(accelerated.bodies, accelerated.rows, s);
    const double aa_s = seconds_since(t);
    t = Clock::now();
    int first_passes = 0;
    if (finish_from > 0.0) {
      Settings loose = s;
      loose.tolerance = s.tolerance * finish_from;
      first_passes = solve_nlgs_anderson(newton.bodies, newton.rows, loose).iterations;
    }
    const double first_s = seconds_since(t);
    NewtonResult nw = solve_newton(newton, s, max_newton, eps);
    nw.total_s += first_s;
    if (finish_from > 0.0) std::printf("      first %d passes, %.4f s\n", first_passes, first_s);
    std::printf(
        "%5d %7zu | %8d %9.4f %9.2e | %6d %4s %5d %9.4f %9.4f %9.0f %9.0f %9.2e %9.2e | %9.2e\n", k,
        input.rows.size(), aa.iterations, aa_s, impulse_error(accelerated, reference),
        nw.iterations, nw.converged ? "yes" : "no", nw.line_search_cuts, nw.total_s, nw.factor_s,
        nw.nnz_k, nw.nnz_lu, impulse_error(newton, reference), nw.residual, cone_violation(newton));
    std::fflush(stdout);
  }
  return 0;
}
