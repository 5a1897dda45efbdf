#include "bench/seed_ensemble.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <tuple>

namespace granular::bench {

namespace {

// The columns of runs.csv (accuracy_sweep.cpp, kRunColumns) this reads.
enum Column {
  kScene,
  kCase,
  kDt,
  kTol,
  kCap,
  kReference,
  kWall,
  kSteps,
  kSweeps,
  kQp = 12,
  kNu = 15,
  kRows = 18,
  kMethod = 19
};

std::string setting_label(const std::vector<std::string>& f) {
  const std::string method = f.size() > kMethod ? f[kMethod] : "nlgs";
  return method + ", dt " + f[kDt] + ", tol " + f[kTol] + ", cap " + f[kCap];
}

struct MeanSe {
  double mean = 0.0, se = 0.0;
};

MeanSe mean_se(const std::vector<double>& v) {
  MeanSe m;
  if (v.empty()) return m;
  for (double x : v)
    m.mean += x;
  m.mean /= double(v.size());
  if (v.size() < 2) return m;
  double var = 0.0;
  for (double x : v)
    var += (x - m.mean) * (x - m.mean);
  m.se = std::sqrt(var / double(v.size() - 1) / double(v.size()));
  return m;
}

}  // namespace

std::vector<SeedRun> read_sweep_runs(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("cannot read " + file.string());
  std::vector<SeedRun> out;
  std::string line;
  std::getline(in, line);  // header
  for (int number = 2; std::getline(in, line); ++number) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');)
      f.push_back(cell);
    if (f.size() != 19 && f.size() != 20)
      throw std::runtime_error(file.string() + ":" + std::to_string(number) + ": " +
                               std::to_string(f.size()) + " fields, expected 19 or 20");
    try {
      SeedRun r;
      r.scene = f[kScene];
      r.shape_case = f[kCase];
      r.setting = setting_label(f);
      r.reference = f[kReference] == "1";
      r.wall_s = std::stod(f[kWall]);
      r.sweeps_per_step = std::stod(f[kSweeps]);
      r.qp = std::stod(f[kQp]);
      r.nu = std::stod(f[kNu]);
      r.rows = std::stoi(f[kRows]);
      out.push_back(r);
    } catch (const std::exception& e) {
      throw std::runtime_error(file.string() + ":" + std::to_string(number) + ": " + e.what());
    }
  }
  return out;
}

bool PairedDifference::certified(double qp_bound, double nu_bound) const {
  return samples >= 2 && ended_early == 0 && std::abs(dqp) + 2.0 * dqp_se <= qp_bound &&
         std::abs(dnu) + 2.0 * dnu_se <= nu_bound;
}

std::vector<PairedDifference> paired_differences(const std::vector<SeedRun>& runs) {
  using Sample = std::pair<std::string, std::string>;  // scene, case
  std::map<Sample, const SeedRun*> reference;
  std::map<std::tuple<std::string, std::string, std::string>, const SeedRun*> seen;
  for (const SeedRun& r : runs) {
    const Sample s{r.scene, r.shape_case};
    if (r.reference) {
      if (!reference.emplace(s, &r).second)
        throw std::invalid_argument("sample " + r.scene + " case " + r.shape_case +
                                    " has two reference runs");
    } else if (!seen.emplace(std::tuple{r.scene, r.shape_case, r.setting}, &r).second) {
      throw std::invalid_argument("sample " + r.scene + " case " + r.shape_case +
                                  " has two runs of " + r.setting);
    }
  }
  // The window a run of each scene holds when it reaches its target strain.
  std::map<std::string, int> full_rows;
  for (const SeedRun& r : runs)
    full_rows[r.scene] = std::max(full_rows[r.scene], r.rows);
  const auto complete = [&](const SeedRun& r) {
    return double(r.rows) >= kCompleteWindowShare * double(full_rows[r.scene]);
  };
  struct Acc {
    std::vector<double> dqp, dnu, wall, ref_wall, sweeps;
    int ended_early = 0, reference_ended_early = 0;
  };
  std::map<std::pair<std::string, std::string>, Acc> by_setting;  // case, setting
  for (const auto& [key, run] : seen) {
    const auto& [scene, shape_case, setting] = key;
    const auto ref = reference.find({scene, shape_case});
    if (ref == reference.end()) continue;
    Acc& a = by_setting[{shape_case, setting}];
    if (!complete(*ref->second)) {
      ++a.reference_ended_early;
      continue;
    }
    if (!complete(*run)) {
      ++a.ended_early;
      continue;
    }
    a.dqp.push_back(run->qp - ref->second->qp);
    a.dnu.push_back(run->nu - ref->second->nu);
    a.wall.push_back(run->wall_s);
    a.ref_wall.push_back(ref->second->wall_s);
    a.sweeps.push_back(run->sweeps_per_step);
  }
  std::vector<PairedDifference> out;
  for (const auto& [key, a] : by_setting) {
    PairedDifference d;
    d.shape_case = key.first;
    d.setting = key.second;
    d.samples = static_cast<int>(a.dqp.size());
    d.ended_early = a.ended_early;
    d.reference_ended_early = a.reference_ended_early;
    const MeanSe q = mean_se(a.dqp), n = mean_se(a.dnu);
    d.dqp = q.mean, d.dqp_se = q.se, d.dnu = n.mean, d.dnu_se = n.se;
    d.wall_s = mean_se(a.wall).mean;
    d.reference_wall_s = mean_se(a.ref_wall).mean;
    d.sweeps_per_step = mean_se(a.sweeps).mean;
    out.push_back(d);
  }
  std::sort(out.begin(), out.end(), [](const PairedDifference& x, const PairedDifference& y) {
    return std::tie(x.shape_case, x.wall_s) < std::tie(y.shape_case, y.wall_s);
  });
  return out;
}

}  // namespace granular::bench
