// The time-versus-error harness (docs/accuracy.md): for a reference scene, which solver
// settings reach a given error in the steady q/p and solid fraction in the least time.
//
//   ./build/bench/accuracy_sweep --out accuracy-run            (the committed, reduced scene)
//   ./build/bench/accuracy_sweep --particles 1000 --inertial 1e-3 --strain 1.0
//       --window-from 0.5 --out accuracy-1000                   (the full scene: many hours)
//
// Per case (A and B): one sample is drawn, deposited and compressed once (study defaults); every
// setting then shears that same compressed sample to the same strain, so settings differ only
// by the solver. A tightly converged run (small dt, small tolerance, high cap) is the
// reference. For each setting: wall time, steps/s, NLGS sweeps per step, the fraction of steps
// that hit the cap, interpenetration (mean and max of the rows' maxima), and the steady-state
// q/p and solid fraction over the window with their standard errors (block means), compared
// with the reference's: a difference is called an error only beside its statistical
// uncertainty sqrt(se^2 + se_ref^2).
//
// Runs go `--jobs` at a time, one thread each (so on this 2-core machine two run side by side,
// the machine's two-process ceiling; every setting is timed that way). Finished runs are kept in
// OUT/runs.csv and skipped when the harness is started again with the same scene, so a long
// sweep can be stopped and resumed. At the end: OUT/accuracy.csv, OUT/pareto-qp.svg,
// OUT/pareto-nu.svg and OUT/accuracy-table.md (the table docs/accuracy.md quotes).
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bench/steady_window.hpp"
#include "picture/pareto_plot.hpp"
#include "picture/svg_writer.hpp"
#include "protocol/simple_shear.hpp"

namespace fs = std::filesystem;
using namespace granular;
using namespace granular::bench;

namespace {

struct Scene {
  std::vector<std::string> cases{"A", "B"};
  int particles = 200;
  double size_span = 0.5;
  double inertial = 1e-2;
  double strain = 0.6;
  double window_from = 0.3;
  std::uint64_t seed = 1;
  double output_every = 0.005;
};

struct Setting {
  double dt = 2e-3, tol = 1.666e-4;
  int cap = 10000;
  bool reference = false;
  ContactSolver method = ContactSolver::Anderson;
  std::string key() const {
    char b[96];
    std::snprintf(b, sizeof b, "%.6g/%.6g/%d/%s", dt, tol, cap, to_string(method));
    return b;
  }
  std::string label() const {
    char b[128];
    std::snprintf(b, sizeof b, "%s, dt %.3g, tol %.3g, cap %d%s", to_string(method), dt, tol, cap,
                  reference ? " (reference)" : "");
    return b;
  }
};

struct Result {
  std::string shape_case;
  Setting setting;
  double wall_s = 0.0;
  std::int64_t steps = 0;
  double iterations_per_step = 0.0, cap_fraction = 0.0;
  double pen_mean = 0.0, pen_max = 0.0;
  WindowStat qp, nu;
};

std::string scene_id(const Scene& s) {
  char b[160];
  std::snprintf(b, sizeof b, "N%d-S%.3g-I%.3g-g%.3g-w%.3g-seed%llu", s.particles, s.size_span,
                s.inertial, s.strain, s.window_from, static_cast<unsigned long long>(s.seed));
  return b;
}

RunParams params_for(const Scene& sc, const std::string& shape_case) {
  RunParams p;
  p.shape_case = shape_case == "B" ? ShapeCase::B : ShapeCase::A;
  p.size_span = sc.size_span;
  p.particles = sc.particles;
  p.seed = sc.seed;
  p.inertial_number = sc.inertial;
  p.target_strain = sc.strain;
  p.output_every_strain = sc.output_every;
  p.checkpoint_every_strain = 1e9;  // the harness keeps no checkpoints of the shear
  // The sample is compressed with NLGS, as the committed scenes were; each setting then shears
  // it with its own method (retune_solver).
  p.solver_method = ContactSolver::Nlgs;
  return p;
}

// The compressed sample of a case, made once and kept in OUT.
std::string compressed_sample(const Scene& sc, const std::string& shape_case, const fs::path& out) {
  const fs::path file = out / ("compressed-" + shape_case + "-" + scene_id(sc) + ".chk");
  if (std::ifstream in(file, std::ios::binary); in) {
    std::stringstream ss;
    ss << in.rdbuf();
    spdlog::info("case {}: compressed sample from {}", shape_case, file.string());
    return ss.str();
  }
  const RunParams p = params_for(sc, shape_case);
  SimpleShear run(p);
  spdlog::info("case {}: compressing {} grains (S {}, lambda {}..{})", shape_case, p.particles,
               p.size_span, p.lambda_min, p.lambda_max);
  const CompressionReport c = run.compress();
  spdlog::info("case {}: compressed in {} steps, nu {:.4f}, p {:.4f}{}", shape_case, c.steps,
               c.solid_fraction, c.p, c.reached ? "" : " (criteria not met)");
  std::ostringstream bytes;
  run.save_checkpoint(bytes);
  std::ofstream(file, std::ios::binary) << bytes.str();
  return bytes.str();
}

Result shear_with(const Scene& sc, const std::string& shape_case, const std::string& sample,
                  const Setting& st, int threads) {
  std::istringstream in(sample);
  SimpleShear run = SimpleShear::load_checkpoint(in, params_for(sc, shape_case));
  run.retune_solver(st.dt, st.tol, st.cap, st.method);
  run.set_threads(threads);
  const RunStats before = run.world().stats();
  const auto t0 = std::chrono::steady_clock::now();
  run.shear({});
  Result r;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const RunStats& after = run.world().stats();
  r.shape_case = shape_case;
  r.setting = st;
  r.steps = after.steps - before.steps;
  const auto steps = static_cast<double>(r.steps);
  r.iterations_per_step =
      static_cast<double>(after.total_iterations - before.total_iterations) / steps;
  r.cap_fraction =
      static_cast<double>(after.steps_not_converged - before.steps_not_converged) / steps;
  int rows = 0;
  for (const SeriesRow& row : run.series()) {
    r.pen_mean += row.max_penetration;
    r.pen_max = std::max(r.pen_max, row.max_penetration);
    ++rows;
  }
  r.pen_mean /= std::max(rows, 1);
  r.qp = window_stat(run.series(), sc.window_from, sc.strain,
                     [](const SeriesRow& x) { return x.q_over_p; });
  r.nu = window_stat(run.series(), sc.window_from, sc.strain,
                     [](const SeriesRow& x) { return x.solid_fraction; });
  return r;
}

const char* kRunColumns =
    "scene,case,dt,tol,cap,reference,wall_s,steps,iterations_per_step,cap_fraction,pen_mean,"
    "pen_max,qp_mean,qp_std,qp_se,nu_mean,nu_std,nu_se,rows,method";

std::string run_line(const std::string& scene, const Result& r) {
  char b[512];
  std::snprintf(b, sizeof b,
                "%s,%s,%.6g,%.6g,%d,%d,%.4f,%lld,%.3f,%.5f,%.6g,%.6g,%.6f,%.6f,%.6f,%.6f,%.6f,"
                "%.6f,%d,%s",
                scene.c_str(), r.shape_case.c_str(), r.setting.dt, r.setting.tol, r.setting.cap,
                r.setting.reference ? 1 : 0, r.wall_s, static_cast<long long>(r.steps),
                r.iterations_per_step, r.cap_fraction, r.pen_mean, r.pen_max, r.qp.mean, r.qp.std,
                r.qp.standard_error, r.nu.mean, r.nu.std, r.nu.standard_error, r.qp.rows,
                to_string(r.setting.method));
  return b;
}

Result parse_run(const std::vector<std::string>& fields);

// Rows of an earlier invocation for the same scene.
std::vector<Result> load_runs(const fs::path& file, const std::string& scene) {
  std::vector<Result> out;
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');)
      f.push_back(cell);
    // 19 fields: written before the method column, when every run used NLGS.
    if ((f.size() != 19 && f.size() != 20) || f[0] != scene) continue;
    try {
      out.push_back(parse_run(f));
    } catch (const std::exception&) {
      spdlog::warn("{}: skipping an unreadable row: {}", file.string(), line);
    }
  }
  return out;
}

Result parse_run(const std::vector<std::string>& f) {
  Result r;
  r.shape_case = f[1];
  r.setting.dt = std::stod(f[2]);
  r.setting.tol = std::stod(f[3]);
  r.setting.cap = std::stoi(f[4]);
  r.setting.reference = f[5] == "1";
  r.setting.method =
      f.size() > 19 && f[19] == "anderson" ? ContactSolver::Anderson : ContactSolver::Nlgs;
  r.wall_s = std::stod(f[6]);
  r.steps = std::stoll(f[7]);
  r.iterations_per_step = std::stod(f[8]);
  r.cap_fraction = std::stod(f[9]);
  r.pen_mean = std::stod(f[10]);
  r.pen_max = std::stod(f[11]);
  r.qp = {std::stod(f[12]), std::stod(f[13]), std::stod(f[14]), std::stoi(f[18])};
  r.nu = {std::stod(f[15]), std::stod(f[16]), std::stod(f[17]), std::stoi(f[18])};
  return r;
}

std::vector<double> parse_list(const std::string& s) {
  std::vector<double> v;
  std::stringstream ss(s);
  for (std::string cell; std::getline(ss, cell, ',');) {
    std::size_t used = 0;
    const double x = std::stod(cell, &used);
    if (used != cell.size() || !(x > 0.0))
      throw std::invalid_argument("bad list value '" + cell + "' in '" + s + "'");
    v.push_back(x);
  }
  return v;
}

struct Comparison {
  double dqp = 0.0, dqp_sigma = 0.0, dnu = 0.0, dnu_sigma = 0.0;
};

Comparison compare(const Result& r, const Result& ref) {
  Comparison c;
  c.dqp = std::abs(r.qp.mean - ref.qp.mean);
  c.dqp_sigma = std::hypot(r.qp.standard_error, ref.qp.standard_error);
  c.dnu = std::abs(r.nu.mean - ref.nu.mean);
  c.dnu_sigma = std::hypot(r.nu.standard_error, ref.nu.standard_error);
  if (r.setting.reference) c = Comparison{0.0, 0.0, 0.0, 0.0};
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Time against error of the solver settings on a reference scene"};
  Scene sc;
  std::string out_dir = "accuracy-run", cases = "A,B";
  std::string dts = "1e-3,2e-3,4e-3,8e-3,1.6e-2", tols = "1e-2,1e-3,1.666e-4,1e-5",
              caps = "30,100,300", extra = "4e-3:1e-3:10000,8e-3:1e-3:10000,8e-3:1e-2:10000";
  std::string ref = "2e-3:1e-5:10000", method = "nlgs";
  int jobs = 2, threads = 1;
  bool report_only = false;
  app.add_option("--out", out_dir, "Folder for the results")->capture_default_str();
  app.add_option("--cases", cases, "Shape cases, comma separated")->capture_default_str();
  app.add_option("--particles", sc.particles, "Grains per sample")
      ->check(CLI::Range(50, 200000))
      ->capture_default_str();
  app.add_option("--size-span", sc.size_span, "S")
      ->check(CLI::Range(0.0, 0.95))
      ->capture_default_str();
  app.add_option("--inertial", sc.inertial, "Inertial number I of the shear")
      ->check(CLI::Range(1e-5, 0.3))
      ->capture_default_str();
  app.add_option("--strain", sc.strain, "Shear strain of every run")
      ->check(CLI::Range(0.01, 10.0))
      ->capture_default_str();
  app.add_option("--window-from", sc.window_from, "Steady window: from this strain to the end")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option("--seed", sc.seed, "Sample seed")->capture_default_str();
  app.add_option("--dt", dts, "Time steps swept (tolerance and cap at the defaults)")
      ->capture_default_str();
  app.add_option("--tol", tols, "Tolerances swept (time step and cap at the defaults)")
      ->capture_default_str();
  app.add_option("--cap", caps, "Sweep caps swept (time step and tolerance at the defaults)")
      ->capture_default_str();
  app.add_option("--method", method,
                 "Contact solve of the settings that do not name one: anderson or nlgs")
      ->check(CLI::IsMember({"anderson", "nlgs"}))
      ->capture_default_str();
  app.add_option("--extra", extra, "More settings, dt:tol:cap[:method], comma separated")
      ->capture_default_str();
  app.add_option("--reference", ref, "The reference setting, dt:tol:cap[:method]")
      ->capture_default_str();
  app.add_option("--jobs", jobs, "Runs side by side (one thread each)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  app.add_option("--threads", threads,
                 "Threads of the solver per run (not part of a run's key: use another --out)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_flag("--report-only", report_only,
               "Run nothing: compare and plot the runs already in OUT/runs.csv");
  CLI11_PARSE(app, argc, argv);
  if (!(sc.window_from < sc.strain)) {
    spdlog::error("--window-from {} must be below --strain {}", sc.window_from, sc.strain);
    return 2;
  }

  std::vector<Setting> settings;
  auto add = [&](Setting s) {
    for (const Setting& t : settings)
      if (t.key() == s.key()) return;
    settings.push_back(s);
  };
  const ContactSolver default_method =
      method == "nlgs" ? ContactSolver::Nlgs : ContactSolver::Anderson;
  // dt:tol:cap, or dt:tol:cap:method (nlgs or anderson; --method when left out).
  auto triple = [default_method](const std::string& s) {
    Setting st;
    st.method = default_method;
    double dt = 0, tol = 0;
    int cap = 0, used = 0;
    if (std::sscanf(s.c_str(), "%lf:%lf:%d%n", &dt, &tol, &cap, &used) != 3 || !(dt > 0) ||
        !(tol > 0) || cap < 1)
      throw std::invalid_argument("setting '" + s + "' is not dt:tol:cap with positive values");
    const std::string rest = s.substr(static_cast<std::size_t>(used));
    if (rest == ":nlgs")
      st.method = ContactSolver::Nlgs;
    else if (rest == ":anderson")
      st.method = ContactSolver::Anderson;
    else if (!rest.empty())
      throw std::invalid_argument("setting '" + s + "': the method after dt:tol:cap must be " +
                                  ":nlgs or :anderson");
    st.dt = dt;
    st.tol = tol;
    st.cap = cap;
    return st;
  };
  try {
    Setting r = triple(ref);
    r.reference = true;
    settings.push_back(r);
    const Setting d;  // the study defaults
    for (double v : parse_list(dts))
      add({v, d.tol, d.cap, false, default_method});
    for (double v : parse_list(tols))
      add({d.dt, v, d.cap, false, default_method});
    for (double v : parse_list(caps))
      add({d.dt, d.tol, int(v), false, default_method});
    std::stringstream ss(extra);
    for (std::string cell; std::getline(ss, cell, ',');)
      if (!cell.empty()) add(triple(cell));
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 2;
  }
  sc.cases.clear();
  {
    std::stringstream ss(cases);
    for (std::string c; std::getline(ss, c, ',');) {
      if (c != "A" && c != "B") {
        spdlog::error("--cases: unknown case '{}' (A or B)", c);
        return 2;
      }
      sc.cases.push_back(c);
    }
  }

  const fs::path out(out_dir);
  fs::create_directories(out);
  const std::string scene = scene_id(sc);
  const fs::path runs_file = out / "runs.csv";
  // Rows of earlier invocations count for the settings of this one only, and which of them is
  // the reference is this invocation's choice.
  std::vector<Result> results;
  for (Result& r : load_runs(runs_file, scene))
    for (const Setting& s : settings)
      if (s.key() == r.setting.key()) {
        r.setting.reference = s.reference;
        results.push_back(r);
      }
  auto done = [&](const std::string& c, const Setting& s) {
    for (const Result& r : results)
      if (r.shape_case == c && r.setting.key() == s.key()) return true;
    return false;
  };
  if (!fs::exists(runs_file)) std::ofstream(runs_file) << kRunColumns << "\n";

  // The compressed samples first (one per case, side by side), then the queue of shears.
  std::map<std::string, std::string> samples;
  if (!report_only) {
    std::mutex m;
    std::vector<std::thread> prep;
    std::vector<std::string> errors;
    for (const std::string& c : sc.cases)
      prep.emplace_back([&, c] {
        try {
          std::string bytes = compressed_sample(sc, c, out);
          std::lock_guard lock(m);
          samples[c] = std::move(bytes);
        } catch (const std::exception& e) {
          std::lock_guard lock(m);
          errors.push_back("case " + c + ": " + e.what());
        }
      });
    for (std::thread& t : prep)
      t.join();
    for (const std::string& e : errors)
      spdlog::error("cannot prepare the sample of {}", e);
    if (!errors.empty()) return 1;
  }
  struct Job {
    std::string shape_case;
    Setting setting;
  };
  std::vector<Job> queue;
  // References first: the comparison needs them, and they are the longest runs.
  for (const Setting& s : settings)
    for (const std::string& c : sc.cases)
      if (!done(c, s) && !report_only) queue.push_back({c, s});
  spdlog::info("scene {}: {} settings x {} cases, {} runs to go ({} done before)", scene,
               settings.size(), sc.cases.size(), queue.size(), results.size());
  std::atomic<std::size_t> next{0};
  std::atomic<int> finished{0};
  std::mutex write_mutex;
  std::vector<std::thread> pool;
  for (int j = 0; j < jobs; ++j)
    pool.emplace_back([&] {
      for (std::size_t k; (k = next.fetch_add(1)) < queue.size();) {
        const Job& job = queue[k];
        spdlog::info("case {}, {}: shearing", job.shape_case, job.setting.label());
        try {
          const Result r =
              shear_with(sc, job.shape_case, samples.at(job.shape_case), job.setting, threads);
          std::lock_guard lock(write_mutex);
          std::ofstream(runs_file, std::ios::app) << run_line(scene, r) << "\n";
          results.push_back(r);
          spdlog::info(
              "[{}/{}] case {}, {}: {:.1f} s, {:.0f} sweeps/step, cap hit {:.1f} %, q/p {:.4f} "
              "+- {:.4f}, nu {:.4f} +- {:.4f}",
              ++finished, queue.size(), r.shape_case, r.setting.label(), r.wall_s,
              r.iterations_per_step, 100 * r.cap_fraction, r.qp.mean, r.qp.standard_error,
              r.nu.mean, r.nu.standard_error);
        } catch (const std::exception& e) {
          spdlog::error("case {}, {}: {}", job.shape_case, job.setting.label(), e.what());
        }
      }
    });
  for (std::thread& t : pool)
    t.join();

  // Comparison with the references.
  std::map<std::string, const Result*> reference;
  for (const Result& r : results)
    if (r.setting.reference) reference[r.shape_case] = &r;
  std::ofstream csv(out / "accuracy.csv");
  csv << "case,dt,tol,cap,reference,wall_s,steps_per_s,iterations_per_step,cap_fraction,"
         "pen_mean,pen_max,qp_mean,qp_se,dqp,dqp_sigma,nu_mean,nu_se,dnu,dnu_sigma\n";
  std::vector<ParetoPoint> qp_points, nu_points;
  std::vector<double> qp_floor, nu_floor;
  std::vector<std::string> names;
  for (std::size_t ci = 0; ci < sc.cases.size(); ++ci) {
    const std::string& c = sc.cases[ci];
    names.push_back("case " + c);
    const auto it = reference.find(c);
    if (it == reference.end()) {
      spdlog::error("case {}: no reference run, no comparison", c);
      qp_floor.push_back(0.0);
      nu_floor.push_back(0.0);
      continue;
    }
    const Result& ref_run = *it->second;
    qp_floor.push_back(2.0 * ref_run.qp.standard_error);
    nu_floor.push_back(2.0 * ref_run.nu.standard_error);
    for (const Result& r : results) {
      if (r.shape_case != c) continue;
      const Comparison k = compare(r, ref_run);
      char b[512];
      std::snprintf(
          b, sizeof b,
          "%s,%.6g,%.6g,%d,%d,%.3f,%.3f,%.2f,%.5f,%.6g,%.6g,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,"
          "%.5f,%.5f\n",
          c.c_str(), r.setting.dt, r.setting.tol, r.setting.cap, r.setting.reference ? 1 : 0,
          r.wall_s, static_cast<double>(r.steps) / r.wall_s, r.iterations_per_step, r.cap_fraction,
          r.pen_mean, r.pen_max, r.qp.mean, r.qp.standard_error, k.dqp, k.dqp_sigma, r.nu.mean,
          r.nu.standard_error, k.dnu, k.dnu_sigma);
      csv << b;
      if (r.setting.reference) continue;
      qp_points.push_back({r.setting.label(), int(ci), r.wall_s, k.dqp, k.dqp_sigma, false});
      nu_points.push_back({r.setting.label(), int(ci), r.wall_s, k.dnu, k.dnu_sigma, false});
    }
  }
  if (qp_points.empty()) {
    spdlog::error("no runs to compare");
    return 1;
  }
  mark_front(qp_points);
  mark_front(nu_points);
  const std::string what = std::to_string(sc.particles) + " grains, S " +
                           svg::format_number(sc.size_span, 4) + ", I " +
                           svg::format_number(sc.inertial, 6);
  std::ofstream(out / "pareto-qp.svg") << pareto_svg(
      qp_points, {"Run time against error of the steady q/p (" + what + ")",
                  "wall time of the shear (s)", "|q/p - q/p reference|", names, qp_floor});
  std::ofstream(out / "pareto-nu.svg") << pareto_svg(
      nu_points, {"Run time against error of the steady solid fraction (" + what + ")",
                  "wall time of the shear (s)", "|nu - nu reference|", names, nu_floor});

  // The recommendation table: per target, the cheapest setting (time summed over the cases)
  // whose error is below the target in every case, with its uncertainty (|d| + 2 sigma <= eps:
  // certified; |d| <= eps only: within the target but not resolved by this sample).
  std::ofstream md(out / "accuracy-table.md");
  md << "Scene: " << what << ", strain " << sc.strain << ", steady window from strain "
     << sc.window_from << ", cases";
  for (const std::string& c : sc.cases)
    md << " " << c;
  Setting reference_setting = settings.front();
  reference_setting.reference = false;  // the label without its "(reference)"
  md << ". Reference: " << reference_setting.label() << ".\n\n";
  md << "| case | reference q/p | reference nu | 2 se(q/p) | 2 se(nu) |\n| --- | ---: | ---: | "
        "---: | ---: |\n";
  for (const std::string& c : sc.cases)
    if (reference.count(c)) {
      const Result& r = *reference[c];
      char b[256];
      std::snprintf(b, sizeof b, "| %s | %.4f | %.4f | %.4f | %.4f |\n", c.c_str(), r.qp.mean,
                    r.nu.mean, 2 * r.qp.standard_error, 2 * r.nu.standard_error);
      md << b;
    }
  md << "\n| setting | time (s, all cases) | sweeps / step (max) | cap hit (max) | max overlap / "
        "dmin |";
  for (const std::string& c : sc.cases)
    md << " dq/p " << c << " (+- 2 sigma) |";
  for (const std::string& c : sc.cases)
    md << " dnu " << c << " (+- 2 sigma) |";
  md << "\n| --- | ---: | ---: | ---: | ---: |";
  for (std::size_t i = 0; i < 2 * sc.cases.size(); ++i)
    md << " ---: |";
  md << "\n";
  struct Row {
    Setting s;
    double time = 0.0, iters = 0.0, cap = 0.0, pen = 0.0;
    std::vector<Comparison> k;
    bool complete = true;
  };
  std::vector<Row> table;
  for (const Setting& s : settings) {
    Row row;
    row.s = s;
    for (const std::string& c : sc.cases) {
      const Result* found = nullptr;
      for (const Result& r : results)
        if (r.shape_case == c && r.setting.key() == s.key()) found = &r;
      if (!found || !reference.count(c)) {
        row.complete = false;
        break;
      }
      row.time += found->wall_s;
      row.iters = std::max(row.iters, found->iterations_per_step);
      row.cap = std::max(row.cap, found->cap_fraction);
      row.pen = std::max(row.pen, found->pen_max);
      row.k.push_back(compare(*found, *reference[c]));
    }
    if (row.complete) table.push_back(row);
  }
  std::sort(table.begin(), table.end(), [](const Row& a, const Row& b) { return a.time < b.time; });
  for (const Row& row : table) {
    char b[256];
    std::snprintf(b, sizeof b, "| %s | %.1f | %.0f | %.1f %% | %.4f |", row.s.label().c_str(),
                  row.time, row.iters, 100 * row.cap, row.pen);
    md << b;
    for (const Comparison& k : row.k) {
      std::snprintf(b, sizeof b, " %.4f (%.4f) |", k.dqp, 2 * k.dqp_sigma);
      md << b;
    }
    for (const Comparison& k : row.k) {
      std::snprintf(b, sizeof b, " %.4f (%.4f) |", k.dnu, 2 * k.dnu_sigma);
      md << b;
    }
    md << "\n";
  }
  md << "\n| target | cheapest setting within it in every case | certified (error + 2 sigma "
        "below the target) |\n| --- | --- | --- |\n";
  for (double eps : {0.01, 0.005}) {
    const Row* within = nullptr;
    const Row* certified = nullptr;
    for (const Row& row : table) {
      if (row.s.reference) continue;
      bool in = true, cert = true;
      for (const Comparison& k : row.k) {
        in = in && k.dqp <= eps;
        cert = cert && k.dqp + 2 * k.dqp_sigma <= eps;
      }
      if (in && !within) within = &row;
      if (cert && !certified) certified = &row;
    }
    char b[256];
    std::snprintf(b, sizeof b, "| dq/p <= %.3g | %s | %s |\n", eps,
                  within ? within->s.label().c_str() : "none",
                  certified ? certified->s.label().c_str()
                            : "none: the noise of this sample is larger than the target");
    md << b;
  }
  spdlog::info("wrote {}, {}, {} and {}", (out / "accuracy.csv").string(),
               (out / "pareto-qp.svg").string(), (out / "pareto-nu.svg").string(),
               (out / "accuracy-table.md").string());
  return 0;
}
