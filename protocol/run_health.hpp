// Run health: is the run the dense, quasi-static flow under pressure P that the study asked for?
//
// Checked on the compression's report and on every time-series row of the shear (the row's
// means over the steps since the previous row):
//
//   check            failure (the run ends FAILED)            warning (the result is kept)
//   stress           a non-finite value, or |sigma_ij| >1000 P |sigma_ij| > 10 P
//   solid_fraction   nu < nu_c - 0.15                         nu < nu_c - 0.07
//   wall_load        wall stress < 0.2 P, 5 rows running      wall stress < 0.6 P or > 1.67 P
//                    over 0.2 of strain or more
//   kinetic_energy   -                                        KE > 5 E_flow
//   compression      -                                        criteria not met
//   isotropy         -                                        compressed |sxx/syy - 1| > 0.1
//   convergence      -                                        > 1 % of shear steps at the sweep cap
//   balance          -                                        steady |sigma - wall load| > B P
//   glued_layers     -                                        grains touching a wall left free
//   period_floor     -                                        period held at its floor
//   thin_sample      -                                        height or period < 2 longest grains
//
// nu_c is the compressed solid fraction, E_flow = M v^2 / 6 the kinetic energy of the mean shear
// profile (grain mass M, top wall velocity v). The top wall starts at full speed, so the first
// rows of a fast shear carry the impact of the glued layer on the sample: 63 P at I = 0.1 for
// 300 grains (a sound run, which warns), 895 P at I = 1 for 40; and the light top wall (one
// layer's mass) bounces off it: away (below 0.2 P) from strain 0.07 to 0.12 at I = 0.1, a
// warning; gone for 0.2 of strain, a failure. A sample whose glued layers met across it (the
// failure these checks were made for) had |sigma_xx| 1.4e18 P in its first row, nu 0.46 against
// nu_c 0.80, then an unloaded wall; the margins to sound samples are in docs/accuracy.md ("Run
// health"). A warning names the first row that tripped it and how many did.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "protocol/run_results.hpp"

namespace granular {

struct HealthIssue {
  std::string check;  // the check's name, as in the table above
  bool fatal = false;
  double strain = 0.0;  // of the first row that tripped it (0 for the compression)
  int rows = 0;         // rows that tripped it
  std::string message;  // the first occurrence, with its values and bound
};

// "check: message" and, when more rows tripped it, " (N rows)": how a warning is shown.
std::string describe(const HealthIssue& issue);

class RunHealth {
 public:
  RunHealth() = default;
  // pressure P, compressed solid fraction nu_c, flow energy E_flow (header).
  RunHealth(double pressure, double compressed_solid_fraction, double flow_energy);

  void check_compression(const CompressionReport& report);
  // Returns the fatal issue when this row ends the run, null otherwise.
  const HealthIssue* check_row(const SeriesRow& row);
  // At the end of the shear: steps that hit the sweep cap, of the shear steps taken.
  void check_convergence(std::int64_t steps_not_converged, std::int64_t shear_steps);
  // At the end of the shear: the contact stress against the wall loads over the steady window.
  void check_balance(const SteadyState& steady);
  void note_unglued(int grains, double height);
  // The compressed cell against the longest grain: the period held at its floor (`floor`,
  // SimpleShear::period_floor) for `floor_steps` compression steps, or a height or period
  // below 2 longest grains.
  void note_cell(std::int64_t floor_steps, double floor, double height, double period,
                 double longest);

  bool failed() const { return fatal_ >= 0; }
  const HealthIssue* failure() const { return failed() ? &issues_[std::size_t(fatal_)] : nullptr; }
  // Every issue, warnings and the failure, in the order they first appeared.
  const std::vector<HealthIssue>& issues() const { return issues_; }
  // "ok", "warning" or "failed".
  const char* status() const;
  // E_flow (header), against which the kinetic energy is checked.
  double flow_energy() const { return flow_energy_; }

 private:
  void warn(const std::string& check, double strain, const std::string& message);
  const HealthIssue* fail(const std::string& check, double strain, const std::string& message);

  double pressure_ = 1.0;
  double nu_c_ = 0.0;
  double flow_energy_ = 0.0;
  std::vector<HealthIssue> issues_;
  int fatal_ = -1;
  int unloaded_rows_ = 0;       // consecutive rows with the wall below the failure bound
  double unloaded_from_ = 0.0;  // strain of the first of them
};

}  // namespace granular
