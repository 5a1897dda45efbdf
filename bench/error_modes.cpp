// Where the error of a partly converged contact solve sits (engine/hot_rows.hpp):
//
//   ./build/bench/error_modes --grains 4000 --problems 3 --passes 20,100,300,1000 --cells 4,16
//
// The packing (bench/dense_packing.hpp) is stepped with the study's solve; the problem of each
// of --problems steps (World::capture_solve_input) is solved tightly (the accelerated NLGS at
// tolerance / 1000) and, from the same warm start, by NLGS (or with --anderson the accelerated
// solve) for each count of --passes, with no convergence check to stop it. The velocity error
// of every grain against the tight solve is weighed by its mass and inertia (an energy), and
// the line gives the share of that energy carried by the grains of largest error (the top 1,
// 5 and 20 %) and, for each cell width of --cells (in mean sizes), by the rigid motion of each
// cell fitted to its grains' errors ("rigid") or its mean translation alone ("trans").
#include <CLI/CLI.hpp>
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <vector>

#include "bench/dense_packing.hpp"
#include "engine/nlgs_anderson.hpp"

using namespace granular;

int main(int argc, char** argv) {
  CLI::App app{"Where the error of a partly converged contact solve sits"};
  int grains = 4000, problems = 6;
  std::vector<int> passes{20, 100, 300};
  std::vector<double> cells{4, 8, 16};
  bool anderson = false;
  app.add_option("--grains", grains, "Grains of the packing")
      ->check(CLI::Range(10, 1000000))
      ->capture_default_str();
  app.add_option("--problems", problems, "Steps whose problems are solved")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--passes", passes, "Passes of each partial solve, e.g. 20,100,300")
      ->delimiter(',')
      ->check(CLI::PositiveNumber);
  app.add_option("--cells", cells, "Cell widths in mean sizes, e.g. 4,16")
      ->delimiter(',')
      ->check(CLI::PositiveNumber);
  app.add_flag("--anderson", anderson, "Partial solves with the accelerated NLGS");
  CLI11_PARSE(app, argc, argv);
  BoxScene scene = bench::dense_sheared_packing({grains, 0.5, 5.0});
  World& w = scene.world;
  Settings s = w.settings();
  s.solver = ContactSolver::Anderson;
  w.set_settings(s);
  w.step();
  const BodyTable& b = w.bodies();
  double mean_d = 0.0;
  int ng = 0;
  for (BodyId i = 0; i < b.size(); ++i)
    if (!b.has_wall[i]) mean_d += 2.0 * w.contactors().radius[i], ++ng;
  mean_d /= ng;
  for (int p = 0; p < problems; ++p) {
    World::SolveInput in;
    w.capture_solve_input(&in);
    w.step();
    w.capture_solve_input(nullptr);
    World::SolveInput ref = in;
    Settings tight = s;
    tight.tolerance = s.tolerance / 1000.0;
    tight.max_iterations = 1000000;
    solve_nlgs_anderson(ref.bodies, ref.rows, tight);
    for (int k : passes) {
      World::SolveInput it = in;
      Settings run = s;
      run.tolerance = 1e-30;
      run.max_iterations = k;
      if (anderson)
        solve_nlgs_anderson(it.bodies, it.rows, run);
      else
        solve_nlgs(it.bodies, it.rows, run);
      // Errors per grain (walls left out), energy weights m and I.
      std::vector<double> ex(b.size()), ey(b.size()), ew(b.size());
      double total = 0.0;
      for (BodyId i = 0; i < b.size(); ++i) {
        if (b.has_wall[i] || b.absorbed[i]) continue;
        ex[i] = it.bodies[i].vx - ref.bodies[i].vx;
        ey[i] = it.bodies[i].vy - ref.bodies[i].vy;
        ew[i] = it.bodies[i].w - ref.bodies[i].w;
        total += b.mass[i] * (ex[i] * ex[i] + ey[i] * ey[i]) + b.inertia[i] * ew[i] * ew[i];
      }
      std::printf("problem %d, %d passes: error energy %.3e |", p, k, total);
      if (!(total > 0.0)) {
        std::printf(" converged: no error left\n");
        continue;
      }
      {
        std::vector<double> e;
        for (BodyId i = 0; i < b.size(); ++i)
          if (!b.has_wall[i] && !b.absorbed[i])
            e.push_back(b.mass[i] * (ex[i] * ex[i] + ey[i] * ey[i]) + b.inertia[i] * ew[i] * ew[i]);
        std::sort(e.begin(), e.end(), std::greater<>());
        double acc = 0.0;
        std::size_t j = 0;
        for (double frac : {0.01, 0.05, 0.2}) {
          for (; j < std::size_t(frac * double(e.size())); ++j)
            acc += e[j];
          std::printf(" top %g%%: %.2f", 100 * frac, acc / total);
        }
        std::printf(" |");
      }
      for (double c : cells) {
        const double h = c * mean_d;
        // Per cell: rigid fit (V, Omega) about the cell's mass centre; and translation only.
        // Cells are taken in the wrapped x, so a cell's grains are never split by the period.
        std::map<std::pair<long, long>, std::vector<BodyId>> grid;
        for (BodyId i = 0; i < b.size(); ++i) {
          if (b.has_wall[i] || b.absorbed[i]) continue;
          double x = std::fmod(b.position[i].x() - w.settings().period_origin, w.period_length());
          if (x < 0) x += w.period_length();
          grid[{long(x / h), long(std::floor(b.position[i].y() / h))}].push_back(i);
        }
        double resid_rigid = 0.0, resid_trans = 0.0;
        std::vector<double> rx, ry;  // each member's arm from the cell's mass centre
        for (const auto& [key, members] : grid) {
          double M = 0, X = 0, Y = 0;
          for (BodyId i : members) {
            M += b.mass[i];
            X += b.mass[i] * b.position[i].x();
            Y += b.mass[i] * b.position[i].y();
          }
          X /= M, Y /= M;
          rx.clear(), ry.clear();
          for (BodyId i : members)
            rx.push_back(b.position[i].x() - X), ry.push_back(b.position[i].y() - Y);
          // Normal equations for (Vx, Vy, Om): v_i = V + Om perp(r_i), w_i = Om.
          Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
          Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
          double tx = 0, ty = 0;
          for (std::size_t j = 0; j < members.size(); ++j) {
            const BodyId i = members[j];
            const double m = b.mass[i], I = b.inertia[i];
            // vx = Vx - Om ry, vy = Vy + Om rx
            const Eigen::Vector3d gx(1, 0, -ry[j]), gy(0, 1, rx[j]), gw(0, 0, 1);
            A += m * (gx * gx.transpose() + gy * gy.transpose()) + I * gw * gw.transpose();
            rhs += m * (gx * ex[i] + gy * ey[i]) + I * gw * ew[i];
            tx += m * ex[i], ty += m * ey[i];
          }
          const Eigen::Vector3d sol = A.ldlt().solve(rhs);
          for (std::size_t j = 0; j < members.size(); ++j) {
            const BodyId i = members[j];
            const double m = b.mass[i], I = b.inertia[i];
            const double dx = ex[i] - (sol[0] - sol[2] * ry[j]),
                         dy = ey[i] - (sol[1] + sol[2] * rx[j]), dw = ew[i] - sol[2];
            resid_rigid += m * (dx * dx + dy * dy) + I * dw * dw;
            const double ux = ex[i] - tx / M, uy = ey[i] - ty / M;
            resid_trans += m * (ux * ux + uy * uy) + I * ew[i] * ew[i];
          }
        }
        std::printf(" cells %g: rigid %.2f trans %.2f (%zu) |", c, 1.0 - resid_rigid / total,
                    1.0 - resid_trans / total, grid.size());
      }
      std::printf("\n");
      std::fflush(stdout);
    }
  }
  return 0;
}
