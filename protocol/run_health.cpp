#include "protocol/run_health.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace granular {

namespace {

// Failure and warning bounds (protocol/run_health.hpp).
constexpr double kStressFail = 1000.0;       // |sigma_ij| / P
constexpr double kStressWarn = 10.0;         // |sigma_ij| / P
constexpr double kSolidFractionFail = 0.15;  // nu_c - nu
constexpr double kSolidFractionWarn = 0.07;  // nu_c - nu
constexpr double kWallFail = 0.2;            // wall normal stress / P ...
constexpr int kWallFailRows = 5;             // ... in this many rows in a row,
constexpr double kWallFailStrain = 0.2;      // ... spanning at least this much strain
constexpr double kWallWarnLow = 0.6;         // wall normal stress / P
constexpr double kWallWarnHigh = 1.0 / 0.6;  // wall normal stress / P
constexpr double kKineticWarn = 5.0;         // KE / E_flow
constexpr double kBalanceWarn = 0.1;         // |steady mean of (sigma - wall load)| / P
constexpr double kAnisotropyWarn = 0.1;      // |sxx/syy - 1| after compression
constexpr double kNotConvergedWarn = 0.01;   // fraction of shear steps at the sweep cap
// Solid fraction below which a compression has diverged rather than densified. Loaded packings
// of rigid frictional grains are far denser (about 0.8 for disks, above 0.6 for elongated
// grains), but a barostat that runs away leaves samples one layer high and thousands of grains
// wide: 150 runs of 50 equal disks at I = 0.02 ended 56 compressions between 1e-5 and 0.21.
constexpr double kCompressedFloor = 0.3;

std::string format(const char* fmt, double a, double b = 0.0, double c = 0.0, double d = 0.0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, a, b, c, d);
  return buf;
}

}  // namespace

std::string describe(const HealthIssue& issue) {
  std::string s = issue.check + ": " + issue.message;
  if (issue.rows > 1) s += " (" + std::to_string(issue.rows) + " rows)";
  return s;
}

RunHealth::RunHealth(double pressure, double compressed_solid_fraction, double flow_energy)
    : pressure_(pressure), nu_c_(compressed_solid_fraction), flow_energy_(flow_energy) {}

void RunHealth::warn(const std::string& check, double strain, const std::string& message) {
  for (HealthIssue& i : issues_)
    if (i.check == check && !i.fatal) {
      ++i.rows;
      return;
    }
  issues_.push_back({check, false, strain, 1, message});
}

const HealthIssue* RunHealth::fail(const std::string& check, double strain,
                                   const std::string& message) {
  if (failed()) return failure();
  issues_.push_back({check, true, strain, 1, message});
  fatal_ = static_cast<int>(issues_.size()) - 1;
  return failure();
}

void RunHealth::check_compression(const CompressionReport& c) {
  if (!(c.solid_fraction >= kCompressedFloor)) {
    fail("compression", 0.0,
         format("the compression ended at solid fraction %.4f after %.0f steps (p %.4f): below "
                "%.2f, the sample diverged instead of densifying",
                c.solid_fraction, double(c.steps), c.p, kCompressedFloor));
    return;
  }
  if (!c.reached)
    warn("compression", 0.0,
         format("compression did not meet its criteria in %.0f steps (nu %.4f, p %.4f)",
                double(c.steps), c.solid_fraction, c.p));
  if (c.reached && std::abs(c.sxx_over_syy - 1.0) > kAnisotropyWarn)
    warn("isotropy", 0.0,
         format("compressed state not isotropic: sxx/syy %.3f, outside 1 +- %.2f", c.sxx_over_syy,
                kAnisotropyWarn));
}

const HealthIssue* RunHealth::check_row(const SeriesRow& r) {
  if (failed()) return failure();
  const double P = pressure_;
  for (double v : {r.sxx, r.syy, r.sxy, r.solid_fraction, r.wall_normal, r.kinetic_energy})
    if (!std::isfinite(v))
      return fail("stress", r.strain,
                  format("a non-finite value in the row at strain %.4f", r.strain));
  const double stress = std::max({std::abs(r.sxx), std::abs(r.syy), std::abs(r.sxy)});
  if (stress > kStressFail * P)
    return fail("stress", r.strain,
                format("stress %.3g at strain %.4f is above %.0f P (P = %g)", stress, r.strain,
                       kStressFail, P));
  if (r.solid_fraction < nu_c_ - kSolidFractionFail)
    return fail("solid_fraction", r.strain,
                format("solid fraction %.4f at strain %.4f, below %.4f (compressed %.4f - 0.15)",
                       r.solid_fraction, r.strain, nu_c_ - kSolidFractionFail, nu_c_));
  // The first row is the state at the start of the shear: no mean over steps yet.
  const bool first = r.strain <= 0.0;
  // A light wall at a high inertial number bounces: one row below the bound is a warning, the
  // wall gone for several rows a failure.
  if (!first && r.wall_normal < kWallFail * P) {
    if (unloaded_rows_++ == 0) unloaded_from_ = r.strain;
  } else {
    unloaded_rows_ = 0;
  }
  // Each row is a mean over the strain since the previous one, so the unloaded rows span
  // rows times the row spacing.
  const double span =
      unloaded_rows_ > 1 ? (r.strain - unloaded_from_) * unloaded_rows_ / double(unloaded_rows_ - 1)
                         : 0.0;
  if (unloaded_rows_ >= kWallFailRows && span >= kWallFailStrain - 1e-9)
    return fail("wall_load", r.strain,
                format("top wall normal stress below %.1f P in every row from strain %.4f to "
                       "%.4f (%.4f at the last): the wall lost the sample",
                       kWallFail, unloaded_from_, r.strain, r.wall_normal));
  if (stress > kStressWarn * P)
    warn("stress", r.strain,
         format("stress %.3g at strain %.4f is above %.0f P (P = %g)", stress, r.strain,
                kStressWarn, P));
  if (r.solid_fraction < nu_c_ - kSolidFractionWarn)
    warn("solid_fraction", r.strain,
         format("solid fraction %.4f at strain %.4f, below %.4f (compressed %.4f - 0.07)",
                r.solid_fraction, r.strain, nu_c_ - kSolidFractionWarn, nu_c_));
  if (!first && (r.wall_normal < kWallWarnLow * P || r.wall_normal > kWallWarnHigh * P))
    warn("wall_load", r.strain,
         format("top wall normal stress %.4f at strain %.4f, outside [%.2f, %.2f] P", r.wall_normal,
                r.strain, kWallWarnLow, kWallWarnHigh));
  if (flow_energy_ > 0.0 && r.kinetic_energy > kKineticWarn * flow_energy_)
    warn("kinetic_energy", r.strain,
         format("kinetic energy %.4g at strain %.4f, above %.0f times the shear profile's %.4g",
                r.kinetic_energy, r.strain, kKineticWarn, flow_energy_));
  return nullptr;
}

void RunHealth::check_convergence(std::int64_t not_converged, std::int64_t shear_steps) {
  if (shear_steps > 0 && double(not_converged) > kNotConvergedWarn * double(shear_steps))
    warn("convergence", 0.0,
         format("%.0f of %.0f steps hit the sweep cap before the tolerance was met",
                double(not_converged), double(shear_steps)));
}

void RunHealth::check_balance(const SteadyState& s) {
  if (s.rows == 0) return;
  const double yy = s.balance_yy.mean, xy = s.balance_xy.mean;
  if (std::abs(yy) > kBalanceWarn || std::abs(xy) > kBalanceWarn)
    warn("balance", s.from_strain,
         format("over the steady window the contact stress differs from the wall loads by "
                "%+.4f P (sigma_yy) and %+.4f P (sigma_xy), beyond %.3f P: the stress is not "
                "the quasi-static one",
                yy, xy, kBalanceWarn));
}

void RunHealth::note_unglued(int grains, double height) {
  if (grains > 0)
    warn("glued_layers", 0.0,
         format("%.0f grain(s) touching a wall reached the other wall's layer (sample %.3f high) "
                "and were left free: the sample is few grains high",
                double(grains), height));
}

void RunHealth::note_cell(std::int64_t floor_steps, double floor, double height, double period,
                          double longest) {
  if (floor_steps > 0)
    warn("period_floor", 0.0,
         format("the compression held the period at its floor (%.3f, twice the widest box a "
                "grain can have) for %.0f steps: "
                "the sample is too narrow for its grains",
                floor, double(floor_steps)));
  if (longest > 0.0 && (height < 2.0 * longest || period < 2.0 * longest))
    warn("thin_sample", 0.0,
         format("the compressed sample is %.2f longest grains high and %.2f wide (longest %.3f): "
                "too few grains for their size span and elongation",
                height / longest, period / longest, longest));
}

const char* RunHealth::status() const {
  if (failed()) return "failed";
  return issues_.empty() ? "ok" : "warning";
}

}  // namespace granular
