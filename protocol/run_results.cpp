#include "protocol/run_results.hpp"

#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

namespace granular {

namespace {

MeanStd mean_std(const std::vector<double>& v) {
  MeanStd m;
  if (v.empty()) return m;
  for (double x : v)
    m.mean += x;
  m.mean /= double(v.size());
  for (double x : v)
    m.std += (x - m.mean) * (x - m.mean);
  m.std = std::sqrt(m.std / double(v.size()));
  return m;
}

}  // namespace

const std::vector<std::string>& series_columns() {
  static const std::vector<std::string> names = {"step",
                                                 "strain",
                                                 "time",
                                                 "solid_fraction",
                                                 "sigma_xx",
                                                 "sigma_yy",
                                                 "sigma_xy",
                                                 "p",
                                                 "q",
                                                 "q_over_p",
                                                 "coordination",
                                                 "floating_fraction",
                                                 "wall_normal",
                                                 "wall_shear",
                                                 "nlgs_iterations",
                                                 "nlgs_residual",
                                                 "max_penetration",
                                                 "kinetic_energy",
                                                 "balance_yy",
                                                 "balance_xy",
                                                 "unbalanced_mean",
                                                 "unbalanced_max",
                                                 "capped_fraction"};
  return names;
}

std::string series_csv_line(const SeriesRow& r) {
  std::ostringstream o;
  o.precision(10);
  o << r.step << ',' << r.strain << ',' << r.time << ',' << r.solid_fraction << ',' << r.sxx << ','
    << r.syy << ',' << r.sxy << ',' << r.p << ',' << r.q << ',' << r.q_over_p << ','
    << r.coordination << ',' << r.floating_fraction << ',' << r.wall_normal << ',' << r.wall_shear
    << ',' << r.nlgs_iterations << ',' << r.nlgs_residual << ',' << r.max_penetration << ','
    << r.kinetic_energy << ',' << r.balance_yy << ',' << r.balance_xy << ',' << r.unbalanced_mean
    << ',' << r.unbalanced_max << ',' << r.capped_fraction;
  return o.str();
}

SteadyState steady_state_of(const std::vector<SeriesRow>& series, double target_strain) {
  SteadyState s;
  s.from_strain = 0.8 * target_strain;
  std::vector<double> nu, qp, p, z, c0, byy, bxy, um, ux;
  double capped = 0.0;
  for (const SeriesRow& r : series) {
    if (r.strain + 1e-12 < s.from_strain) continue;
    nu.push_back(r.solid_fraction);
    qp.push_back(r.q_over_p);
    p.push_back(r.p);
    z.push_back(r.coordination);
    c0.push_back(r.floating_fraction);
    byy.push_back(r.balance_yy);
    bxy.push_back(r.balance_xy);
    um.push_back(r.unbalanced_mean);
    ux.push_back(r.unbalanced_max);
    capped += r.capped_fraction;
  }
  s.rows = static_cast<int>(nu.size());
  s.solid_fraction = mean_std(nu);
  s.q_over_p = mean_std(qp);
  s.p = mean_std(p);
  s.coordination = mean_std(z);
  s.floating_fraction = mean_std(c0);
  s.balance_yy = mean_std(byy);
  s.balance_xy = mean_std(bxy);
  s.unbalanced_mean = mean_std(um);
  s.unbalanced_max = mean_std(ux);
  s.capped_fraction = nu.empty() ? 0.0 : capped / double(nu.size());
  return s;
}

}  // namespace granular
