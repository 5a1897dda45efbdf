// The protocol campaign: many small samples, each compressed and sheared a short way, each
// judged twice — by run health (protocol/run_health.hpp) and by this program's own,
// independent reading of what the run produced — so that a departure run health lets through
// (a silent failure) is counted:
//
//   ./build/bench/protocol_campaign --runs 60 --jobs 2 --csv campaign.csv
//
// The configurations are drawn, reproducibly for a --seed, from: case A, B or CUSTOM (a table
// with its most elongated grains in the middle of the size range); S in {0, 0.3, 0.6, 0.9,
// 0.95}; lambda_max 2 or 5 (10 for one run in ten); 50, 100 or 300 grains; I in {1e-3, 1e-2,
// 1e-1}; NLGS tolerance in {1e-2, 1e-3, 1e-4}; the sample's seed. Each run is compressed within
// --compress-steps and sheared to --strain, or less when that takes more than
// --max-shear-steps (the start of the shear, where the glued layers meet and the top wall
// starts, is always covered).
//
// The departures read off each run (a run may show several):
//   exception       the engine or the protocol refused the run (with its message)
//   not_reached     the compression did not meet its criteria
//   anisotropic     compressed sxx/syy outside 1 +- 0.1
//   thin            compressed height below 2 lengths of the longest grain
//   collapse        a row's solid fraction below the compressed one - 0.1
//   unloaded        a row (after the first) with the top wall's normal stress below 0.2 P
//   kinetic         a row's kinetic energy above 10 times the shear profile's M v^2 / 6
//   inertial        the inertial number measured from the rows' mean p off the target by > 50 %
//   not_converged   more than 1 % of the steps at the sweep cap
// and a departure is silent when run health says "ok" for that run and study validation would
// accept its study (a run with fewer grains than protocol/sample.hpp's sample_scale asks for is
// refused before it starts, so its departures never reach a result; it is run all the same, as
// the protocol must stay sound on it). The table printed at the end counts runs per departure,
// how many of them validation refuses and how many are silent, and runs per run health status;
// docs/accuracy.md ("Run health") records it. With --fail-on-silent the program exits 1 when a
// departure is silent or a run ends in an exception (the reduced campaign of the test suite).
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "geometry/shape.hpp"
#include "protocol/sample.hpp"
#include "protocol/simple_shear.hpp"

using namespace granular;

namespace {

struct Config {
  RunParams params;
  int index = 0;
};

struct Outcome {
  std::vector<std::string> departures;
  std::string health = "ok";
  bool refused = false;       // study validation refuses this run's study: too few grains
  std::string health_checks;  // the checks run health raised, "check:fatal|..."
  std::string error;
  double nu_c = 0.0, min_nu = 0.0, sxx_syy = 0.0, height_in_lengths = 0.0, max_ke_ratio = 0.0;
  double seconds = 0.0;
};

std::vector<Config> draw_configs(int runs, std::uint64_t seed, double strain) {
  std::mt19937_64 rng(seed);
  auto pick = [&](const auto& v) { return v[std::size_t(rng() % v.size())]; };
  const std::vector<ShapeCase> cases = {ShapeCase::A, ShapeCase::B, ShapeCase::Custom};
  const std::vector<double> spans = {0.0, 0.3, 0.6, 0.9, 0.95};
  const std::vector<int> grains = {50, 100, 300};
  const std::vector<double> inertial = {1e-3, 1e-2, 1e-1};
  const std::vector<double> tolerance = {1e-2, 1e-3, 1e-4};
  std::vector<Config> out;
  for (int i = 0; i < runs; ++i) {
    RunParams p;
    p.shape_case = pick(cases);
    p.size_span = pick(spans);
    p.lambda_min = 1.0;
    p.lambda_max = i % 10 == 9 ? 10.0 : pick(std::vector<double>{2.0, 5.0});
    if (p.shape_case == ShapeCase::Custom)
      p.custom_lambda = {{0.0, 1.0}, {0.5, p.lambda_max}, {1.0, 1.0}};
    p.particles = pick(grains);
    p.inertial_number = pick(inertial);
    p.tolerance = pick(tolerance);
    p.seed = 1 + rng() % 1000;
    p.target_strain = strain;
    p.output_every_strain = strain / 20.0;
    p.checkpoint_every_strain = strain;
    out.push_back({p, i});
  }
  return out;
}

Outcome run_one(RunParams p, std::int64_t max_shear_steps, std::int64_t compress_steps) {
  Outcome o;
  const auto start = std::chrono::steady_clock::now();
  try {
    // The shear rate is I sqrt(P) / <d> with <d> near 1: bound the strain by the step budget.
    const double per_step = p.inertial_number * std::sqrt(p.pressure) * p.time_step;
    const double budget = double(max_shear_steps) * per_step;
    if (p.target_strain > budget) {
      p.target_strain = budget;
      p.output_every_strain = budget / 20.0;
      p.checkpoint_every_strain = budget;
    }
    o.refused = p.particles < sample_scale(p).min_particles;
    SimpleShear run(p);
    const CompressionReport c = run.compress(compress_steps);
    o.nu_c = c.solid_fraction;
    o.sxx_syy = c.sxx_over_syy;
    const ContactorTable& k = run.world().contactors();
    o.height_in_lengths = c.height / run.longest_grain();
    if (!c.reached) o.departures.push_back("not_reached");
    if (std::abs(c.sxx_over_syy - 1.0) > 0.1) o.departures.push_back("anisotropic");
    if (o.height_in_lengths < 2.0) o.departures.push_back("thin");
    run.shear(ShearObserver{});
    const auto& rows = run.series();
    const double flow = [&] {
      double area = 0.0;
      for (ContactorId i = 0; i < k.size(); ++i)
        if (k.kind[i] != ShapeKind::Wall)
          area += rcr_area(2.0 * k.radius[i], 1.0 + k.half_length[i] / k.radius[i]);
      return area * run.wall_velocity() * run.wall_velocity() / 6.0;
    }();
    o.min_nu = 1.0;
    bool collapse = false, unloaded = false, kinetic = false;
    double p_sum = 0.0;
    int p_rows = 0;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const SeriesRow& r = rows[i];
      o.min_nu = std::min(o.min_nu, r.solid_fraction);
      collapse = collapse || r.solid_fraction < o.nu_c - 0.1;
      if (i > 0) {
        unloaded = unloaded || r.wall_normal < 0.2 * p.pressure;
        p_sum += r.p;
        ++p_rows;
      }
      o.max_ke_ratio = std::max(o.max_ke_ratio, flow > 0.0 ? r.kinetic_energy / flow : 0.0);
      kinetic = kinetic || (flow > 0.0 && r.kinetic_energy > 10.0 * flow);
    }
    if (collapse) o.departures.push_back("collapse");
    if (unloaded) o.departures.push_back("unloaded");
    if (kinetic) o.departures.push_back("kinetic");
    if (p_rows > 0) {
      const double p_mean = p_sum / p_rows;
      const double measured =
          run.shear_rate() * run.mean_size() / std::sqrt(std::max(p_mean, 1e-300));
      if (std::abs(measured / p.inertial_number - 1.0) > 0.5) o.departures.push_back("inertial");
    }
    const auto& st = run.world().stats();
    if (double(st.steps_not_converged) > 0.01 * double(st.steps))
      o.departures.push_back("not_converged");
    o.health = run.health().status();
    for (const HealthIssue& i : run.health().issues())
      o.health_checks += (o.health_checks.empty() ? "" : "|") + i.check + (i.fatal ? ":fatal" : "");
  } catch (const std::exception& e) {
    o.departures.push_back("exception");
    o.health = "exception";
    o.error = e.what();
  }
  o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"The protocol campaign: many small runs, each judged by run health and on its own"};
  int runs = 60, jobs = 2;
  std::uint64_t seed = 1;
  double strain = 0.2;
  std::int64_t max_shear_steps = 20000, compress_steps = 20000;
  std::string csv;
  bool fail_on_silent = false;
  app.add_option("--runs", runs, "Configurations drawn")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  app.add_option("--jobs", jobs, "Runs at once")->check(CLI::Range(1, 256))->capture_default_str();
  app.add_option("--seed", seed, "Seed of the draw of configurations")->capture_default_str();
  app.add_option("--strain", strain, "Shear strain of each run")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-shear-steps", max_shear_steps,
                 "Shear steps at most per run (the strain is cut to fit)")
      ->check(CLI::Range(std::int64_t(1), std::int64_t(100000000)))
      ->capture_default_str();
  app.add_option("--compress-steps", compress_steps, "Step budget of each compression")
      ->check(CLI::Range(std::int64_t(1), std::int64_t(100000000)))
      ->capture_default_str();
  app.add_option("--csv", csv, "One line per run");
  app.add_flag("--fail-on-silent", fail_on_silent,
               "Exit 1 when a departure is silent or a run ends in an exception");
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::err);  // the runs' own warnings are what is counted here

  const std::vector<Config> configs = draw_configs(runs, seed, strain);
  std::vector<Outcome> outcomes(configs.size());
  std::atomic<std::size_t> next{0}, done{0};
  std::mutex print;
  std::vector<std::thread> team;
  for (int j = 0; j < jobs; ++j)
    team.emplace_back([&] {
      for (std::size_t i; (i = next++) < configs.size();) {
        outcomes[i] = run_one(configs[i].params, max_shear_steps, compress_steps);
        std::lock_guard lock(print);
        std::fprintf(stderr, "\r%zu/%zu runs", ++done, configs.size());
      }
    });
  for (std::thread& t : team)
    t.join();
  std::fprintf(stderr, "\n");

  std::map<std::string, int> departures, refused, silent, health;
  int sound = 0, refused_runs = 0;
  for (const Outcome& o : outcomes) {
    ++health[o.health];
    if (o.refused) ++refused_runs;
    if (o.departures.empty()) ++sound;
    for (const std::string& d : o.departures) {
      ++departures[d];
      if (o.refused) ++refused[d];
      if (o.health == "ok" && !o.refused) ++silent[d];
    }
  }
  if (!csv.empty()) {
    std::ofstream out(csv);
    out << "index,case,size_span,lambda_max,particles,inertial_number,tolerance,seed,nu_c,"
           "sxx_over_syy,height_in_lengths,min_nu,max_ke_ratio,departures,health,health_checks,"
           "refused,seconds,error\n";
    for (std::size_t i = 0; i < configs.size(); ++i) {
      const RunParams& p = configs[i].params;
      const Outcome& o = outcomes[i];
      std::string d;
      for (const std::string& x : o.departures)
        d += (d.empty() ? "" : "|") + x;
      std::string err = o.error;
      std::replace(err.begin(), err.end(), ',', ';');
      std::replace(err.begin(), err.end(), '\n', ' ');
      out << i << ',' << to_string(p.shape_case) << ',' << p.size_span << ',' << p.lambda_max << ','
          << p.particles << ',' << p.inertial_number << ',' << p.tolerance << ',' << p.seed << ','
          << o.nu_c << ',' << o.sxx_syy << ',' << o.height_in_lengths << ',' << o.min_nu << ','
          << o.max_ke_ratio << ',' << d << ',' << o.health << ',' << o.health_checks << ','
          << (o.refused ? 1 : 0) << ',' << o.seconds << ',' << err << '\n';
    }
  }
  std::printf("%zu runs, %d without any departure, %d with too few grains for validation\n\n",
              configs.size(), sound, refused_runs);
  std::printf("%-14s %6s %8s %8s\n", "departure", "runs", "refused", "silent");
  for (const auto& [d, n] : departures)
    std::printf("%-14s %6d %8d %8d\n", d.c_str(), n, refused.count(d) ? refused[d] : 0,
                silent.count(d) ? silent[d] : 0);
  std::printf("\n%-14s %6s\n", "run health", "runs");
  for (const auto& [h, n] : health)
    std::printf("%-14s %6d\n", h.c_str(), n);
  int silent_total = 0;
  for (const auto& [d, n] : silent)
    silent_total += n;
  std::printf("\nsilent departures: %d\n", silent_total);
  const int exceptions = departures.count("exception") ? departures["exception"] : 0;
  return fail_on_silent && (silent_total > 0 || exceptions > 0) ? 1 : 0;
}
