#include "server/result_check.hpp"

#include <cmath>
#include <string>

#include "study/study_error.hpp"

namespace granular::server {

namespace {

void require(bool ok, const std::string& field, const std::string& rule, double got) {
  if (!ok) throw StudyError(field, field + " " + rule + " (got " + exact(got) + ")");
}

// A mean in [lo, hi] (open at the ends `open_lo`, `open_hi`), a finite deviation >= 0.
void check_mean_std(const v1::MeanStd& v, const std::string& field, double lo, double hi,
                    bool open_lo = false, bool open_hi = false) {
  const double m = v.mean();
  const bool above = open_lo ? m > lo : m >= lo;
  const bool below = open_hi ? m < hi : m <= hi;
  require(std::isfinite(m) && above && below, field + ".mean",
          std::string("must be in ") + (open_lo ? "(" : "[") + exact(lo) + ", " + exact(hi) +
              (open_hi ? ")" : "]"),
          m);
  require(std::isfinite(v.std()) && v.std() >= 0.0, field + ".std", "must be finite and >= 0",
          v.std());
}

// A solve check: finite, or NaN (not measured), never infinite.
void check_solve(const v1::MeanStd& v, const std::string& field) {
  require(!std::isinf(v.mean()), field + ".mean", "must be finite or NaN", v.mean());
  require(!std::isinf(v.std()) && !(v.std() < 0.0), field + ".std", "must be finite or NaN, >= 0",
          v.std());
}

}  // namespace

std::string exact(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

void check_result(const v1::RunResult& r) {
  require(r.rows() >= 1, "rows", "must be >= 1: a result averages a steady window", r.rows());
  // A compression short of its criteria is run health's warning, not a failure: such a result
  // is kept, but never silently.
  bool warned = false;
  for (const std::string& w : r.warnings())
    warned = warned || w.starts_with("compression:");
  require(r.compression_reached() || warned, "compression_reached",
          "is false without run health's compression warning", 0.0);
  require(std::isfinite(r.from_strain()) && r.from_strain() >= 0.0, "from_strain",
          "must be finite and >= 0", r.from_strain());
  check_mean_std(r.solid_fraction(), "solid_fraction", 0.0, 1.0, true, true);
  check_mean_std(r.q_over_p(), "q_over_p", 0.0, 2.0);
  check_mean_std(r.p(), "p", 0.0, 1e300, true);
  check_mean_std(r.coordination(), "coordination", 0.0, 50.0);
  check_mean_std(r.floating_fraction(), "floating_fraction", 0.0, 1.0);
  require(std::isfinite(r.compression_solid_fraction()) && r.compression_solid_fraction() > 0.0 &&
              r.compression_solid_fraction() < 1.0,
          "compression_solid_fraction", "must be in (0, 1)", r.compression_solid_fraction());
  check_solve(r.balance_yy(), "balance_yy");
  check_solve(r.balance_xy(), "balance_xy");
  check_solve(r.unbalanced_mean(), "unbalanced_mean");
  check_solve(r.unbalanced_max(), "unbalanced_max");
  const double c = r.capped_fraction();
  require(std::isnan(c) || (c >= 0.0 && c <= 1.0), "capped_fraction", "must be in [0, 1] or NaN",
          c);
}

}  // namespace granular::server
