#include "analysis/fabric.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace granular {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

FourierFit nan_fit() {
  return {kNaN, kNaN, kNaN};
}

// A cosine form from its constant and its doubled-angle vector mean * a * (cos 2t0, sin 2t0).
FourierFit cosine_fit(double mean, double vc, double vs) {
  FourierFit f;
  f.mean = mean;
  if (mean == 0.0) return f;  // nothing to normalise by: no branch or no force
  f.a = std::hypot(vc, vs) / std::abs(mean);
  f.theta = axial_angle(mean > 0.0 ? vc : -vc, mean > 0.0 ? vs : -vs);
  return f;
}

}  // namespace

const char* to_string(FitMethod m) {
  return m == FitMethod::Moments ? "moments" : "least_squares";
}

FitMethod fit_method_from_string(std::string_view text) {
  if (text == "moments") return FitMethod::Moments;
  if (text == "least_squares") return FitMethod::LeastSquares;
  throw std::invalid_argument("fit method '" + std::string(text) +
                              "' is neither moments nor least_squares");
}

double axial_angle(double c, double s) {
  if (c == 0.0 && s == 0.0) return 0.0;
  double t = 0.5 * std::atan2(s, c);
  if (t < 0.0) t += kPi;
  if (t >= kPi) t -= kPi;
  return t;
}

double FourierFit::cosine_form(double t) const {
  return mean * (1.0 + a * std::cos(2.0 * (t - theta)));
}

double FourierFit::sine_form(double t) const {
  return -mean * a * std::sin(2.0 * (t - theta));
}

double Anisotropies::q_over_p_sum() const {
  return 0.5 * (branch.a + radial_force.a + orthoradial_force.a + length.a);
}

double Anisotropies::q_over_p_root() const {
  const double s = branch.a * branch.a + radial_force.a * radial_force.a +
                   orthoradial_force.a * orthoradial_force.a + length.a * length.a;
  return 0.5 * std::sqrt(s);
}

double AngularDistributions::bin_width() const {
  return kPi / bins;
}

double AngularDistributions::centre(int k) const {
  return (k + 0.5) * bin_width();
}

FabricAccumulator::FabricAccumulator(int bins) : bins_(bins) {
  if (bins < 1)
    throw std::invalid_argument("fabric: bin count " + std::to_string(bins) + " must be >= 1");
  width_ = kPi / bins;
  clear();
}

void FabricAccumulator::clear() {
  const std::size_t b = static_cast<std::size_t>(bins_);
  bin_n_.assign(b, 0.0);
  bin_fn_.assign(b, 0.0);
  bin_ft_.assign(b, 0.0);
  bin_l_.assign(b, 0.0);
  n_ = fn_ = l_ = 0.0;
  c_ = s_ = fn_c_ = fn_s_ = ft_c_ = ft_s_ = l_c_ = l_s_ = 0.0;
}

void FabricAccumulator::add_branch(const Vec2& l, const Vec2& f) {
  const double len = l.norm();
  Vec2 n = l / len;
  Vec2 force = f;
  if (n.y() < 0.0 || (n.y() == 0.0 && n.x() < 0.0)) {
    n = -n;
    force = -force;
  }
  const double fn = force.dot(n);
  const double ft = force.dot(perp(n));
  // Doubled angle without trigonometry: cos 2 theta = nx^2 - ny^2, sin 2 theta = 2 nx ny.
  const double c = n.x() * n.x() - n.y() * n.y();
  const double s = 2.0 * n.x() * n.y();
  const double theta = std::atan2(n.y(), n.x());  // in [0, pi) after the turn above
  int k = static_cast<int>(theta / width_);
  k = k < 0 ? 0 : (k >= bins_ ? bins_ - 1 : k);
  bin_n_[k] += 1.0;
  bin_fn_[k] += fn;
  bin_ft_[k] += ft;
  bin_l_[k] += len;
  n_ += 1.0;
  fn_ += fn;
  l_ += len;
  c_ += c;
  s_ += s;
  fn_c_ += fn * c;
  fn_s_ += fn * s;
  ft_c_ += ft * c;
  ft_s_ += ft * s;
  l_c_ += len * c;
  l_s_ += len * s;
}

void FabricAccumulator::add(const Frame& frame, const ContactNetwork& network) {
  for (const ContactPair& p : network.pairs) {
    if (!p.active || p.with_wall()) continue;
    const Vec2& l = frame.contacts[p.first].branch;
    if (!(l.squaredNorm() > 0.0))
      throw std::invalid_argument("fabric: the branch of contact " + std::to_string(p.first) +
                                  " has zero length");
    add_branch(l, p.force);
  }
}

AngularDistributions FabricAccumulator::distributions() const {
  AngularDistributions d;
  d.bins = bins_;
  d.count = bin_n_;
  const std::size_t b = static_cast<std::size_t>(bins_);
  d.probability.assign(b, 0.0);
  d.radial_force.assign(b, kNaN);
  d.orthoradial_force.assign(b, kNaN);
  d.length.assign(b, kNaN);
  for (std::size_t k = 0; k < b; ++k) {
    if (n_ > 0.0) d.probability[k] = bin_n_[k] / (n_ * width_);
    if (bin_n_[k] == 0.0) continue;
    d.radial_force[k] = bin_fn_[k] / bin_n_[k];
    d.orthoradial_force[k] = bin_ft_[k] / bin_n_[k];
    d.length[k] = bin_l_[k] / bin_n_[k];
  }
  return d;
}

Anisotropies FabricAccumulator::fit(FitMethod method) const {
  return method == FitMethod::Moments ? fit_moments() : fit_least_squares();
}

// The second-order forms are solved exactly from sums over the branches. With complex
// doubled-angle moments M_g = (1/N) sum g e^{2 i theta} and A_g = a_g e^{2 i theta_g}:
//   M_1   = A_B / 2                         (P_B alone)
//   M_g   = G (A_B + A_g) / 2               (g = f'_n or l, G the form's constant)
//   <g>   = G (1 + Re(A_B conj A_g) / 2)    (the plain mean over branches)
//   M_ft  = -i F A_ft / 2                   (F the f'_n form's constant)
// (the cross terms of two cos 2 forms only feed the constant and the 4 theta harmonic), so
//   G = (<g> - Re(A_B conj M_g)) / (1 - |A_B|^2 / 2),  A_g = 2 M_g / G - A_B,
//   A_ft = 2 i M_ft / F.
Anisotropies FabricAccumulator::fit_moments() const {
  Anisotropies out;
  out.branch.mean = out.orthoradial_force.mean = 1.0 / kPi;
  if (n_ == 0.0) return out;
  const double bx = 2.0 * c_ / n_, by = 2.0 * s_ / n_;  // A_B
  out.branch = cosine_fit(1.0, bx, by);
  out.branch.mean = 1.0 / kPi;
  const double ab2 = bx * bx + by * by;
  auto weighted = [&](double sum, double sc, double ss) {
    const double mean = sum / n_, mx = sc / n_, my = ss / n_;
    // Beyond a_B = 1 the form of P_B is negative somewhere and the correction has no meaning:
    // the plain mean is used.
    const double g = ab2 <= 1.0 ? (mean - (bx * mx + by * my)) / (1.0 - 0.5 * ab2) : mean;
    if (g == 0.0) return FourierFit{};
    return cosine_fit(g, g * (2.0 * mx / g - bx), g * (2.0 * my / g - by));
  };
  out.radial_force = weighted(fn_, fn_c_, fn_s_);
  out.length = weighted(l_, l_c_, l_s_);
  const double f = out.radial_force.mean;
  FourierFit& t = out.orthoradial_force;
  t.mean = f;
  if (f != 0.0) {
    // F A_ft = 2 i M_ft = 2 (-Im M_ft + i Re M_ft).
    const FourierFit g = cosine_fit(f, -2.0 * ft_s_ / n_, 2.0 * ft_c_ / n_);
    t.a = g.a;
    t.theta = g.theta;
  }
  return out;
}

HarmonicFit fit_second_harmonic(const std::vector<double>& t, const std::vector<double>& y) {
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d r = Eigen::Vector3d::Zero();
  int points = 0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (!std::isfinite(y[k])) continue;
    const Eigen::Vector3d row(1.0, std::cos(2.0 * t[k]), std::sin(2.0 * t[k]));
    a += row * row.transpose();
    r += row * y[k];
    ++points;
  }
  if (points < 3) return {kNaN, kNaN, kNaN};
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(a);
  if (lu.rank() < 3) return {kNaN, kNaN, kNaN};
  const Eigen::Vector3d c = lu.solve(r);
  return {c[0], c[1], c[2]};
}

Anisotropies FabricAccumulator::fit_least_squares() const {
  Anisotropies out;
  out.branch.mean = out.orthoradial_force.mean = 1.0 / kPi;
  if (n_ == 0.0) return out;
  const AngularDistributions d = distributions();
  std::vector<double> t(static_cast<std::size_t>(bins_));
  for (int k = 0; k < bins_; ++k)
    t[k] = d.centre(k);
  const HarmonicFit pb = fit_second_harmonic(t, d.probability);
  if (!std::isfinite(pb.c0)) return {nan_fit(), nan_fit(), nan_fit(), nan_fit()};
  out.branch = cosine_fit(pb.c0, pb.c1, pb.c2);
  const HarmonicFit fn = fit_second_harmonic(t, d.radial_force);
  const HarmonicFit ft = fit_second_harmonic(t, d.orthoradial_force);
  const HarmonicFit l = fit_second_harmonic(t, d.length);
  out.radial_force = std::isfinite(fn.c0) ? cosine_fit(fn.c0, fn.c1, fn.c2) : nan_fit();
  out.length = std::isfinite(l.c0) ? cosine_fit(l.c0, l.c1, l.c2) : nan_fit();
  FourierFit& o = out.orthoradial_force;
  o.mean = out.radial_force.mean;
  if (!std::isfinite(ft.c0) || !std::isfinite(o.mean)) {
    o = nan_fit();
  } else if (o.mean != 0.0) {
    // -F a sin 2(t - t0) = F a sin 2t0 cos 2t - F a cos 2t0 sin 2t: F a e^{2 i t0} = -c2 + i c1.
    const FourierFit g = cosine_fit(o.mean, -ft.c2, ft.c1);
    o.a = g.a;
    o.theta = g.theta;
  }
  return out;
}

}  // namespace granular
