#include "report/trend_check.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <optional>

namespace granular::report {

namespace {

// Least squares of a polynomial of `degree` (1 or 2) through the points: the coefficients and
// their standard errors. Weighted by the bars (taken as twice the standard deviation of each
// mean), with the covariance scaled up by the reduced chi-square when the points scatter more
// than their bars say; when some bar is zero (a steady window of one row), unweighted, with the
// scatter about the fit as the only measure of the error. Empty when there are too few points
// for the scatter to say anything.
struct Fit {
  Eigen::VectorXd c, se;
};
std::optional<Fit> fit(const std::vector<const FigurePoint*>& pts, int degree) {
  const int n = static_cast<int>(pts.size()), m = degree + 1;
  if (n < m + 1) return std::nullopt;
  const bool weighted =
      std::all_of(pts.begin(), pts.end(), [](const FigurePoint* p) { return p->error > 0.0; });
  Eigen::MatrixXd A(n, m);
  Eigen::VectorXd y(n), w(n);
  for (int i = 0; i < n; ++i) {
    double p = 1.0;
    for (int j = 0; j < m; ++j, p *= pts[i]->x)
      A(i, j) = p;
    y(i) = pts[i]->mean;
    const double sigma = pts[i]->error / 2.0;
    w(i) = weighted ? 1.0 / (sigma * sigma) : 1.0;
  }
  const Eigen::MatrixXd N = A.transpose() * w.asDiagonal() * A;
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(N);
  if (!lu.isInvertible()) return std::nullopt;
  Eigen::MatrixXd cov = lu.inverse();
  Fit f;
  f.c = cov * (A.transpose() * w.asDiagonal() * y);
  const Eigen::VectorXd r = y - A * f.c;
  const double chi2 = r.dot(w.asDiagonal() * r) / (n - m);
  cov *= weighted ? std::max(1.0, chi2) : chi2;
  f.se = cov.diagonal().cwiseSqrt();
  return f;
}

std::string num(double v, int decimals = 4) {
  return fixed_text(v, decimals);
}

}  // namespace

TrendCheck check(const Claim& claim, const std::vector<FigurePoint>& points) {
  TrendCheck t;
  t.claim = claim.text;
  std::vector<const FigurePoint*> own;
  for (const FigurePoint& p : points)
    if (p.series == claim.series && p.x >= claim.x_from - 1e-9 && p.x <= claim.x_to + 1e-9)
      own.push_back(&p);
  switch (claim.kind) {
    case Claim::Increases:
    case Claim::Decreases:
    case Claim::Constant: {
      const auto f = fit(own, 1);
      if (!f) {
        t.detail = "fewer than 3 points";
        return t;
      }
      const double b = f->c(1), se = f->se(1);
      t.detail = "slope " + num(b) + ", standard error " + num(se);
      if (claim.kind == Claim::Constant) {
        double lo = own.front()->x, hi = lo, mean = 0.0;
        for (const FigurePoint* p : own) {
          lo = std::min(lo, p->x);
          hi = std::max(hi, p->x);
          mean += p->mean / double(own.size());
        }
        const double range = hi - lo;
        const double most = (std::abs(b) + 2.0 * se) * range;
        const double least = (std::abs(b) - 2.0 * se) * range;
        const double allowed = claim.tolerance > 0.0 ? claim.tolerance : 0.15 * std::abs(mean);
        t.verdict = least > allowed  ? Verdict::Contrary
                    : most < allowed ? Verdict::Reproduced
                                     : Verdict::NotResolved;
        t.detail += "; over the range it changes by " + num(std::max(least, 0.0)) + " to " +
                    num(most) + " against " + num(allowed) +
                    (claim.tolerance > 0.0 ? std::string(" allowed") : " (15 % of the mean)");
        return t;
      }
      const double sign = claim.kind == Claim::Increases ? 1.0 : -1.0;
      t.verdict = sign * b > 2.0 * se    ? Verdict::Reproduced
                  : -sign * b > 2.0 * se ? Verdict::Contrary
                                         : Verdict::NotResolved;
      return t;
    }
    case Claim::MinimumNear:
    case Claim::MaximumNear: {
      const auto f = fit(own, 2);
      if (!f) {
        t.detail = "fewer than 4 points";
        return t;
      }
      // A maximum is a minimum of the negated parabola.
      const double sign = claim.kind == Claim::MinimumNear ? 1.0 : -1.0;
      const double c = sign * f->c(2), se = f->se(2);
      const char* right = claim.kind == Claim::MinimumNear ? "convex" : "concave";
      const char* wrong = claim.kind == Claim::MinimumNear ? "concave" : "convex";
      if (c > 2.0 * se) {
        const double vertex = -f->c(1) / (2.0 * f->c(2));
        // The right shape, but the vertex elsewhere: the shape agrees, the place does not.
        t.verdict =
            std::abs(vertex - claim.at) <= claim.near ? Verdict::Reproduced : Verdict::Differs;
        t.detail = std::string(right) + " (curvature " + num(f->c(2)) + ", standard error " +
                   num(se) + "), " + (sign > 0 ? "lowest" : "highest") + " at " + num(vertex, 2);
      } else if (c < -2.0 * se) {
        t.verdict = Verdict::Contrary;
        t.detail = std::string(wrong) + " (curvature " + num(f->c(2)) + ", standard error " +
                   num(se) + ")";
      } else {
        t.detail = "curvature " + num(f->c(2)) + " within twice its standard error " + num(se);
      }
      return t;
    }
    case Claim::Value: {
      const FigurePoint* at = nullptr;
      for (const FigurePoint* p : own)
        if (std::abs(p->x - claim.at) < 1e-9) at = p;
      if (!at) {
        t.detail = "no point at " + num(claim.at, 2);
        return t;
      }
      const double d = at->mean - claim.value;
      const double bound = at->error > 0.0 ? at->error : 0.005;
      t.verdict = std::abs(d) <= bound ? Verdict::Agrees : Verdict::Differs;
      t.detail = "measured " + num(at->mean) + " +- " + num(at->error) + " against " +
                 num(claim.value, 3) + " (difference " + num(d) + ")";
      return t;
    }
    case Claim::Between: {
      if (own.empty()) {
        t.detail = "no points";
        return t;
      }
      std::string outside;
      double lo = own.front()->mean, hi = lo;
      for (const FigurePoint* p : own) {
        lo = std::min(lo, p->mean);
        hi = std::max(hi, p->mean);
        // A value that is not a number is not inside any range.
        if (!std::isfinite(p->mean) || p->mean + p->error < claim.value ||
            p->mean - p->error > claim.high)
          outside += (outside.empty() ? "" : ", ") + num(p->mean, 2) + " at " + num(p->x, 2);
      }
      t.verdict = outside.empty() ? Verdict::Agrees : Verdict::Differs;
      t.detail = "means from " + num(lo, 2) + " to " + num(hi, 2) +
                 (outside.empty() ? std::string(", every bar reaching into the range")
                                  : "; outside with their bars: " + outside);
      return t;
    }
  }
  return t;
}

}  // namespace granular::report
