// Which cheap solver settings are certified: the paired differences of each setting from the
// reference over many samples (bench/seed_ensemble.hpp), from the runs.csv that accuracy_sweep
// writes for each seed (docs/accuracy.md, "Certified settings"):
//
//   for s in $(seq 1 16); do
//     ./build/bench/accuracy_sweep --out cert --seed $s --dt "" --tol "" --cap ""
//         --extra 2e-3:1e-3:10000:anderson,4e-3:1e-3:10000:anderson
//         --reference 2e-3:1e-5:10000:anderson          (one command line)
//   done
//   ./build/bench/certify_settings cert/runs.csv
#include <CLI/CLI.hpp>

#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "bench/seed_ensemble.hpp"

using namespace granular::bench;

int main(int argc, char** argv) {
  CLI::App app{"Settings certified against the reference over many samples"};
  std::vector<std::string> files;
  double qp_bound = 0.01, nu_bound = 0.002;
  std::string csv_path;
  app.add_option("runs", files, "runs.csv files written by accuracy_sweep")->required();
  app.add_option("--qp-bound", qp_bound, "Largest |mean difference| + 2 SE in q/p")
      ->capture_default_str();
  app.add_option("--nu-bound", nu_bound, "Largest |mean difference| + 2 SE in solid fraction")
      ->capture_default_str();
  app.add_option("--csv", csv_path, "Also write the table as CSV here");
  CLI11_PARSE(app, argc, argv);
  try {
    std::vector<SeedRun> runs;
    for (const std::string& f : files) {
      const std::vector<SeedRun> more = read_sweep_runs(f);
      runs.insert(runs.end(), more.begin(), more.end());
    }
    const std::vector<PairedDifference> diffs = paired_differences(runs);
    std::printf(
        "| case | setting | samples | ended early (reference) | dq/p (+- 2 SE) | dnu (+- 2 SE) "
        "| s / run (reference) | sweeps / step | certified |\n| --- | --- | ---: | ---: | ---: | "
        "---: | ---: | ---: | --- |\n");
    std::ofstream csv;
    if (!csv_path.empty()) {
      csv.open(csv_path);
      csv << "case,setting,samples,ended_early,reference_ended_early,dqp,dqp_se,dnu,dnu_se,"
             "wall_s,reference_wall_s,sweeps_per_step,certified\n";
    }
    std::map<std::string, std::set<std::string>> certified_in;  // setting -> cases
    std::map<std::string, double> wall;                         // setting -> summed wall time
    std::set<std::string> cases;
    for (const PairedDifference& d : diffs) {
      const bool ok = d.certified(qp_bound, nu_bound);
      std::printf(
          "| %s | %s | %d | %d (%d) | %+.4f +- %.4f | %+.5f +- %.5f | %.1f (%.1f) | %.0f | %s |\n",
          d.shape_case.c_str(), d.setting.c_str(), d.samples, d.ended_early,
          d.reference_ended_early, d.dqp, 2.0 * d.dqp_se, d.dnu, 2.0 * d.dnu_se, d.wall_s,
          d.reference_wall_s, d.sweeps_per_step, ok ? "yes" : "no");
      if (csv.is_open())
        csv << d.shape_case << ",\"" << d.setting << "\"," << d.samples << ',' << d.ended_early
            << ',' << d.reference_ended_early << ',' << d.dqp << ',' << d.dqp_se << ',' << d.dnu
            << ',' << d.dnu_se << ',' << d.wall_s << ',' << d.reference_wall_s << ','
            << d.sweeps_per_step << ',' << (ok ? 1 : 0) << '\n';
      cases.insert(d.shape_case);
      wall[d.setting] += d.wall_s;
      if (ok) certified_in[d.setting].insert(d.shape_case);
    }
    std::string best;
    for (const auto& [setting, in] : certified_in)
      if (in == cases && (best.empty() || wall[setting] < wall[best])) best = setting;
    if (best.empty())
      std::printf("\nno setting is certified in every case at |dq/p| <= %g and |dnu| <= %g\n",
                  qp_bound, nu_bound);
    else
      std::printf(
          "\ncheapest setting certified in every case at |dq/p| <= %g and |dnu| <= %g: "
          "%s\n",
          qp_bound, nu_bound, best.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "certify_settings: %s\n", e.what());
    return 1;
  }
  return 0;
}
