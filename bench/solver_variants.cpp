// Sweeps per step of the contact solve under variants of the NLGS, each stepped from the same
// state of a dense sheared packing (bench/dense_packing.hpp):
//
//   ./build/bench/solver_variants --grains 1000 --steps 20
//
// Each variant starts from a copy of the prepared packing, takes one step that is not counted
// (the first step after a change of settings), then --steps steps; the table gives the mean and
// the median of the sweeps per step and the seconds per step, on one thread, or on each thread
// count of --threads (e.g. --threads 1,2: every variant on one thread, then on two, so their
// ratio is measured within one run):
//
//   ./build/bench/solver_variants --grains 4000 --steps 10 --only "warm 1" --threads 1,2
//
// The packing's elongation grows with size (the study's case A; --lambda-max 1: disks);
// --case-b takes one whose elongation falls with size instead (large grains round).
//
// --order rebuilds the packing with its grains numbered in another order first (random, by x
// or y, in bands, along a Hilbert curve: the sweep visits contacts in their bodies' order),
// and --no-reference skips the reference solve below:
//
//   ./build/bench/solver_variants --grains 4000 --steps 300 --order random --no-reference
//
// --same-problems K takes another way round the trajectories: the packing is stepped K + 1
// times with the study's solve (the first step is not kept), and the problem each later step
// solved (World::capture_solve_input: the
// free velocities with the warm start applied, and the rows) is solved again by every variant
// from that same start, on one thread (or with --threads T, one count, by the partitioned solve
// on T threads, nlgs_partitioned.hpp). The passes of two variants then differ by the solve
// alone, where in the default mode each variant's steps follow its own trajectory, which moves
// a mean over 60 steps by 10-20 % (docs/performance.md, "Contact solve"). "impulse err" is
// then the mean over the problems of the RMS impulse difference from a tight solve of the same
// problem (the accelerated NLGS at tolerance / 1000) over the RMS impulse; --steps and
// --reference-anderson do not apply:
//
//   ./build/bench/solver_variants --grains 4000 --same-problems 40 --only "anderson 5"
//
// Same problem, same answer: the uncounted first step starts every variant from the same state
// with the same contacts, so its contact forces are compared with a reference solve of that
// step (NLGS at the tolerance / 1000): "force err" is the root-mean-square of the force
// differences over the root-mean-square force, and "max err" the largest difference over the
// mean normal force.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include <cmath>
#include <random>

#include <chrono>
#include <memory>

#include "bench/dense_packing.hpp"
#include "bench/impulse_error.hpp"
#include "engine/nlgs_anderson.hpp"
#include "geometry/shape.hpp"

using namespace granular;
using granular::bench::impulse_error;

namespace {

struct Variant {
  std::string name;
  double warm = 1.0;
  int anderson = 0;    // memory; 0: plain NLGS
  int block = -1;      // Settings::sweep_block_rows; -1: --block-rows
  double omega = 1.0;  // Settings::relaxation
  double hot = 0.0;    // Settings::hot_row_fraction
};

// The packing rebuilt with its grains numbered in another order (the walls stay first and
// last): "built" keeps the order, "random" shuffles it. The rebuilt world starts without the
// previous step's impulses.
BoxScene renumbered(const BoxScene& from, const std::string& order) {
  const World& src = from.world;
  const BodyTable& b = src.bodies();
  const ContactorTable& c = src.contactors();
  if (c.size() != b.size())
    throw std::invalid_argument("--order: a box scene with one contactor per body is expected");
  std::vector<BodyId> grains;
  for (BodyId i = 0; i < b.size(); ++i)
    if (b.absorbed[i]) throw std::invalid_argument("--order: a glued body cannot be renumbered");
  for (BodyId i = 0; i < b.size(); ++i)
    if (i != from.bottom && i != from.top) grains.push_back(i);
  const auto sort_by = [&](auto key) {
    std::vector<double> k(b.size());
    for (BodyId i : grains)
      k[i] = key(i);
    std::stable_sort(grains.begin(), grains.end(), [&](BodyId x, BodyId y) { return k[x] < k[y]; });
  };
  double mean_d = 0.0;
  for (BodyId i : grains)
    mean_d += 2.0 * c.radius[i];
  mean_d /= double(grains.size());
  const auto px = [&](BodyId i) {
    const double x = std::fmod(b.position[i].x() - src.settings().period_origin, from.period);
    return x < 0.0 ? x + from.period : x;
  };
  if (order == "random") {
    std::mt19937_64 rng(12345);
    std::shuffle(grains.begin(), grains.end(), rng);
  } else if (order == "y") {
    sort_by([&](BodyId i) { return b.position[i].y(); });
  } else if (order == "x") {
    sort_by([&](BodyId i) { return px(i); });
  } else if (order.rfind("bands", 0) == 0) {
    // Bands of this many mean sizes in y, x within a band.
    const double sizes = order.size() > 5 ? std::atof(order.c_str() + 5) : 4.0;
    if (!(sizes > 0.0) || !std::isfinite(sizes))
      throw std::invalid_argument("--order " + order +
                                  ": the band height must be a positive number");
    const double h = sizes * mean_d;
    sort_by(
        [&](BodyId i) { return std::floor(b.position[i].y() / h) * 4.0 * from.period + px(i); });
  } else if (order == "hilbert") {
    const double cell = mean_d;
    sort_by([&](BodyId i) {
      std::uint32_t x = std::uint32_t(px(i) / cell),
                    y = std::uint32_t(std::max(0.0, b.position[i].y() / cell));
      std::uint64_t d = 0;
      for (std::uint32_t sz = 1u << 15; sz > 0; sz >>= 1) {
        const std::uint32_t rx = (x & sz) ? 1 : 0, ry = (y & sz) ? 1 : 0;
        d += std::uint64_t(sz) * sz * ((3 * rx) ^ ry);
        if (ry == 0) {
          if (rx == 1) x = sz - 1 - x, y = sz - 1 - y;
          std::swap(x, y);
        }
      }
      return double(d);
    });
  } else if (order != "built") {
    throw std::invalid_argument("--order " + order +
                                ": expected built, random, x, y, bands<h> or hilbert");
  }
  BoxScene out{World(src.settings()), 0, 0, from.period, from.grain_area};
  World& w = out.world;
  const auto copy_dofs = [&](BodyId to, BodyId i) {
    for (int a = 0; a < 3; ++a) {
      w.set_dof(to, Axis(a), b.mode[i][std::size_t(a)], b.imposed[i][std::size_t(a)]);
      w.set_force(to, Axis(a), b.force[i][std::size_t(a)]);
    }
    w.set_velocity(to, b.velocity[i], b.angular_velocity[i]);
  };
  // One contactor per body in a box scene, contactor k on body k.
  out.bottom = w.add_wall(b.position[from.bottom].y(), c.wall_side[from.bottom],
                          b.mass[from.bottom], c.material[from.bottom]);
  copy_dofs(out.bottom, from.bottom);
  for (BodyId i : grains) {
    const double d = 2.0 * c.radius[i], lambda = 1.0 + 2.0 * c.half_length[i] / d;
    const double density = b.mass[i] / rcr_area(d, lambda);
    const BodyId k = w.add_grain(b.position[i], b.angle[i], d, lambda, c.material[i], density);
    copy_dofs(k, i);
  }
  out.top = w.add_wall(b.position[from.top].y(), c.wall_side[from.top], b.mass[from.top],
                       c.material[from.top]);
  copy_dofs(out.top, from.top);
  // Settle the impulses back with the study's solve before anything is measured.
  Settings s = w.settings();
  const Settings keep = s;
  s.solver = ContactSolver::Anderson;
  w.set_settings(s);
  for (int k = 0; k < 30; ++k)
    w.step();
  w.set_settings(keep);
  return out;
}

// The variant's settings on top of the scene's.
Settings variant_settings(Settings s, const Variant& v, double tol, int block_rows) {
  s.tolerance = tol;
  s.warm_start_scale = v.warm;
  s.relaxation = v.omega;
  s.hot_row_fraction = v.hot;
  s.solver = v.anderson > 0 ? ContactSolver::Anderson : ContactSolver::Nlgs;
  s.anderson_memory = std::max(1, v.anderson);
  // The cached packing may be a snapshot older than the blocked schedule (loaded unblocked).
  s.sweep_block_rows = v.block >= 0 ? v.block : block_rows;
  return s;
}

// --same-problems: every variant solves the problems of the same recorded steps.
void same_problems(const BoxScene& prepared, const std::vector<Variant>& variants,
                   const std::vector<std::string>& only, int problems, double tol, int block_rows,
                   bool each, bool with_reference, int threads) {
  BoxScene driver = prepared;
  Settings study = driver.world.settings();
  study.tolerance = tol;
  study.solver = ContactSolver::Anderson;
  study.sweep_block_rows = block_rows;
  driver.world.set_settings(study);
  driver.world.step();  // the first step after a change of settings is not recorded
  std::vector<World::SolveInput> recorded(static_cast<std::size_t>(problems));
  std::vector<World::SolveInput> reference;
  for (World::SolveInput& in : recorded) {
    driver.world.capture_solve_input(&in);
    driver.world.step();
  }
  driver.world.capture_solve_input(nullptr);
  Settings tight = study;
  tight.tolerance = tol / 1000.0;
  tight.max_iterations = 1000000;
  if (with_reference)
    for (const World::SolveInput& in : recorded) {
      reference.push_back(in);
      const NlgsResult r =
          solve_nlgs_anderson(reference.back().bodies, reference.back().rows, tight);
      if (!r.converged)
        spdlog::warn("the reference of problem {} stopped at its cap, residual {:.3g}",
                     reference.size() - 1, r.residual);
    }
  std::printf("%d recorded steps, %zu to %zu rows, solved on %d thread(s)\n", problems,
              recorded.front().rows.size(), recorded.back().rows.size(), threads);
  std::unique_ptr<PartitionedNlgs> partitioned;
  if (threads > 1) partitioned = std::make_unique<PartitionedNlgs>(threads);
  std::printf("%-30s %12s %12s %12s %10s %8s %11s\n", "variant", "passes mean", "passes med",
              "passes sum", "s / solve", "capped", "impulse err");
  for (const Variant& v : variants) {
    if (!only.empty() && std::none_of(only.begin(), only.end(), [&](const std::string& o) {
          return v.name.find(o) != std::string::npos;
        }))
      continue;
    if (v.warm != 1.0) {
      std::printf("%-30s (a recorded problem carries the study's warm start; skipped)\n",
                  v.name.c_str());
      continue;
    }
    const Settings s = variant_settings(study, v, tol, block_rows);
    std::vector<int> passes;
    double seconds = 0.0, err = 0.0;
    int capped = 0;
    for (std::size_t k = 0; k < recorded.size(); ++k) {
      World::SolveInput in = recorded[k];
      const auto t0 = std::chrono::steady_clock::now();
      const NlgsResult r =
          partitioned ? partitioned->solve(in.bodies, in.rows, in.body_x, in.body_kind, in.row_x,
                                           in.period_origin, in.period_length, s)
          : s.solver == ContactSolver::Anderson ? solve_nlgs_anderson(in.bodies, in.rows, s)
                                                : solve_nlgs(in.bodies, in.rows, s);
      seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      passes.push_back(r.iterations);
      capped += r.converged ? 0 : 1;
      if (with_reference) err += impulse_error(in, reference[k]);
      if (each) std::printf("  problem %zu: %d passes\n", k, r.iterations);
    }
    long sum = 0;
    for (int x : passes)
      sum += x;
    std::nth_element(passes.begin(), passes.begin() + problems / 2, passes.end());
    char err_text[32] = "-";
    if (with_reference) std::snprintf(err_text, sizeof err_text, "%.2e", err / problems);
    std::printf("%-30s %12.0f %12d %12ld %10.4f %8d %11s\n", v.name.c_str(), double(sum) / problems,
                passes[std::size_t(problems / 2)], sum, seconds / problems, capped, err_text);
    std::fflush(stdout);
  }
}

int run(int argc, char** argv);

}  // namespace

// A refused option or scene ends the program with its message and status 2.
int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "solver_variants: %s\n", e.what());
    return 2;
  }
}

namespace {

int run(int argc, char** argv) {
  CLI::App app{"Sweeps per step of NLGS variants on one dense sheared packing"};
  int grains = 1000, steps = 20;
  double lambda_max = 5.0, tol = 1.666e-4;
  app.add_option("--grains", grains, "Grains of the packing")->capture_default_str();
  bool case_b = false;
  app.add_flag("--case-b", case_b,
               "The elongation falls with size (large grains round, the study's case B) instead "
               "of growing");
  app.add_option("--lambda-max", lambda_max, "Largest elongation (1: disks)")
      ->capture_default_str();
  app.add_option("--steps", steps, "Steps measured per variant")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--tol", tol, "NLGS tolerance")->capture_default_str();
  std::vector<std::string> only;
  bool each = false;
  std::vector<int> thread_counts{1};
  app.add_option("--threads", thread_counts, "Thread counts each variant runs on, e.g. 1,2")
      ->delimiter(',')
      ->check(CLI::Range(1, 64));
  int reference_memory = 0;
  int block_rows = Settings{}.sweep_block_rows;
  app.add_option("--block-rows", block_rows,
                 "Settings::sweep_block_rows of the variants not named unblocked (the blocked "
                 "schedule, engine/nlgs.hpp)")
      ->capture_default_str();
  app.add_option("--reference-anderson", reference_memory,
                 "Solve the reference step with Anderson acceleration of this memory (0: plain "
                 "NLGS; a 10 000-grain reference takes hours without it)")
      ->capture_default_str();
  app.add_flag("--each", each, "Print every step's sweeps");
  bool no_reference = false;
  app.add_flag("--no-reference", no_reference,
               "Skip the reference solve (the force error columns are then blank)");
  app.add_option("--only", only,
                 "Run only the variants whose name contains one of these texts, separated by |")
      ->delimiter('|');
  std::string order;
  app.add_option("--order", order,
                 "Rebuild the packing with its grains numbered in this order first: built (as "
                 "prepared), random, x, y, bands<sizes> (bands that many mean sizes high, by x "
                 "within; bands alone: 4) or hilbert");
  int problems = 0;
  app.add_option("--same-problems", problems,
                 "Record the problems of this many steps of the study's solve and solve each "
                 "with every variant from the same start (on the one count of --threads)")
      ->check(CLI::Range(1, 1000));
  CLI11_PARSE(app, argc, argv);

  const BoxScene& cached = bench::dense_sheared_packing({grains, 0.5, lambda_max, 0.4, case_b});
  const BoxScene prepared = order.empty() ? cached : renumbered(cached, order);
  const std::vector<Variant> variants = {
      {"nlgs, warm 1", 1.0},
      {"nlgs unblocked, warm 1", 1.0, 0, 0},
      {"nlgs, warm 0.9", 0.9},
      {"anderson 3, warm 1", 1.0, 3},
      {"anderson 5, warm 1", 1.0, 5},
      {"anderson 5 unblocked, warm 1", 1.0, 5, 0},
      {"anderson 5, blocks 2000", 1.0, 5, 2000},
      {"anderson 5, blocks 8000", 1.0, 5, 8000},
      {"anderson 8, warm 1", 1.0, 8},
      {"anderson 10, warm 1", 1.0, 10},
      {"anderson 5, warm 0.9", 0.9, 5},
      {"nlgs, omega 1.3", 1.0, 0, -1, 1.3},
      {"nlgs, omega 1.6", 1.0, 0, -1, 1.6},
      {"anderson 5, omega 0.8", 1.0, 5, -1, 0.8},
      {"anderson 5, omega 1.2", 1.0, 5, -1, 1.2},
      {"anderson 5, omega 1.4", 1.0, 5, -1, 1.4},
      {"anderson 5 unblocked, hot 0.02", 1.0, 5, 0, 1.0, 0.02},
      {"anderson 5 unblocked, hot 0.05", 1.0, 5, 0, 1.0, 0.05},
      {"anderson 5 unblocked, hot 0.1", 1.0, 5, 0, 1.0, 0.1},
      {"anderson 3 unblocked, hot 0.05", 1.0, 3, 0, 1.0, 0.05},
  };
  if (problems > 0) {
    if (thread_counts.size() != 1) {
      std::string given;
      for (const int t : thread_counts)
        given += (given.empty() ? "" : ",") + std::to_string(t);
      throw std::invalid_argument("--same-problems solves on one thread count; --threads " + given +
                                  " names " + std::to_string(thread_counts.size()));
    }
    std::printf("%d grains, lambda up to %g%s, tolerance %g\n", grains, lambda_max,
                case_b ? " on the smallest (case B)" : "", tol);
    same_problems(prepared, variants, only, problems, tol, block_rows, each, !no_reference,
                  thread_counts.front());
    return 0;
  }
  std::printf("%d grains, lambda up to %g, tolerance %g, %d steps per variant\n", grains,
              lambda_max, tol, steps);
  // The reference forces of the first step.
  std::vector<ContactRecord> reference;
  if (!no_reference) {
    BoxScene scene = prepared;
    Settings s = scene.world.settings();
    s.tolerance = tol / 1000.0;
    s.max_iterations = 1000000;
    s.solver = reference_memory > 0 ? ContactSolver::Anderson : ContactSolver::Nlgs;
    s.anderson_memory = std::max(1, reference_memory);
    scene.world.set_settings(s);
    const StepReport r = scene.world.step();
    scene.world.contact_records(reference);
    std::printf("reference step: %d sweeps, residual %.3g\n", r.iterations, r.residual);
  }
  double mean_fn = 0.0;
  for (const ContactRecord& c : reference)
    mean_fn += c.fn;
  mean_fn /= static_cast<double>(std::max<std::size_t>(1, reference.size()));
  const auto force_error = [&](const std::vector<ContactRecord>& got, double& max_err) {
    double d2 = 0.0, f2 = 0.0;
    max_err = 0.0;
    if (reference.empty() || got.size() != reference.size()) return std::nan("");
    for (std::size_t i = 0; i < got.size(); ++i) {
      if (got[i].a != reference[i].a || got[i].b != reference[i].b) return std::nan("");
      const double dn = got[i].fn - reference[i].fn, dt = got[i].ft - reference[i].ft;
      d2 += dn * dn + dt * dt;
      f2 += reference[i].fn * reference[i].fn + reference[i].ft * reference[i].ft;
      max_err = std::max(max_err, std::hypot(dn, dt) / mean_fn);
    }
    return std::sqrt(d2 / f2);
  };
  std::printf("%-30s %8s %12s %12s %10s %8s %10s %10s\n", "variant", "threads", "sweeps mean",
              "sweeps med", "s / step", "capped", "force err", "max err");
  for (const Variant& v : variants)
    for (const int threads : thread_counts) {
      if (!only.empty() && std::none_of(only.begin(), only.end(), [&](const std::string& o) {
            return v.name.find(o) != std::string::npos;
          }))
        continue;
      BoxScene scene = prepared;
      World& w = scene.world;
      w.set_threads(threads);
      w.set_settings(variant_settings(w.settings(), v, tol, block_rows));
      w.step();
      std::vector<ContactRecord> first;
      w.contact_records(first);
      double max_err = 0.0;
      const double err = force_error(first, max_err);
      std::vector<int> sweeps;
      double seconds = 0.0;
      int capped = 0;
      for (int k = 0; k < steps; ++k) {
        const StepReport r = w.step();
        sweeps.push_back(r.iterations);
        if (each) std::printf("  step %d: %d sweeps\n", k, r.iterations);
        seconds += r.seconds_total;
        capped += r.converged ? 0 : 1;
      }
      double mean = 0.0;
      for (int x : sweeps)
        mean += x;
      mean /= steps;
      std::nth_element(sweeps.begin(), sweeps.begin() + steps / 2, sweeps.end());
      std::printf("%-30s %8d %12.0f %12d %10.4f %8d %10.2e %10.2e\n", v.name.c_str(), threads, mean,
                  sweeps[steps / 2], seconds / steps, capped, err, max_err);
    }
  return 0;
}

}  // namespace
