#include "engine/settings.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace granular {

namespace {

[[noreturn]] void refuse(const std::string& name, double value, const std::string& rule) {
  std::ostringstream msg;
  msg.precision(17);
  msg << "settings." << name << " " << rule << " (got " << value << ")";
  throw std::invalid_argument(msg.str());
}

}  // namespace

const char* to_string(ConvergenceNorm norm) {
  return norm == ConvergenceNorm::Quad ? "Quad" : "Maxm";
}

const char* to_string(ContactSolver solver) {
  return solver == ContactSolver::Nlgs ? "nlgs" : "anderson";
}

void FrictionTable::set(int a, int b, double mu) {
  if (a < 0 || b < 0)
    throw std::invalid_argument("friction material ids must be >= 0 (got " + std::to_string(a) +
                                ", " + std::to_string(b) + ")");
  if (!(mu >= 0.0) || !std::isfinite(mu)) {
    std::ostringstream msg;
    msg << "settings.friction(" << a << "," << b << ") must be finite and >= 0 (got " << mu << ")";
    throw std::invalid_argument(msg.str());
  }
  const int needed = std::max(a, b) + 1;
  if (needed > n_) {
    // Grow: new pairs take the value of pair (0, 0) until set.
    std::vector<double> grown(static_cast<size_t>(needed) * needed, mu_[0]);
    for (int i = 0; i < n_; ++i)
      for (int j = 0; j < n_; ++j)
        grown[i * needed + j] = mu_[i * n_ + j];
    mu_ = std::move(grown);
    n_ = needed;
  }
  mu_[a * n_ + b] = mu;
  mu_[b * n_ + a] = mu;
}

double FrictionTable::get(int a, int b) const {
  if (a < 0 || b < 0 || a >= n_ || b >= n_) return mu_[0];
  return mu_[a * n_ + b];
}

void Settings::validate() const {
  if (!(time_step > 0.0) || !std::isfinite(time_step))
    refuse("time_step", time_step, "must be finite and > 0");
  if (!(theta >= 0.5 && theta <= 1.0)) refuse("theta", theta, "must be in [0.5, 1]");
  if (!(tolerance > 0.0) || !std::isfinite(tolerance))
    refuse("tolerance", tolerance, "must be finite and > 0");
  if (max_iterations < 1) refuse("max_iterations", max_iterations, "must be >= 1");
  if (check_every < 1) refuse("check_every", check_every, "must be >= 1");
  if (!(relaxation > 0.0 && relaxation <= 2.0))
    refuse("relaxation", relaxation, "must be in (0, 2]");
  if (solver != ContactSolver::Nlgs && solver != ContactSolver::Anderson)
    refuse("solver", static_cast<int>(solver), "must be Nlgs or Anderson");
  if (anderson_memory < 1 || anderson_memory > 50)
    refuse("anderson_memory", anderson_memory, "must be in [1, 50]");
  if (sweep_block_rows < 0)
    refuse("sweep_block_rows", sweep_block_rows, "must be >= 0 (0 sweeps every row in turn)");
  if (!(hot_row_fraction >= 0.0 && hot_row_fraction <= 1.0))
    refuse("hot_row_fraction", hot_row_fraction, "must be in [0, 1] (0 leaves hot rows out)");
  if (!std::isfinite(gravity.x())) refuse("gravity.x", gravity.x(), "must be finite");
  if (!std::isfinite(gravity.y())) refuse("gravity.y", gravity.y(), "must be finite");
  if (!(alert_distance > 0.0) || !std::isfinite(alert_distance))
    refuse("alert_distance", alert_distance, "must be finite and > 0");
  if (!(neighbour_skin >= 0.0) || !std::isfinite(neighbour_skin))
    refuse("neighbour_skin", neighbour_skin, "must be finite and >= 0");
  if (!std::isfinite(period_origin)) refuse("period_origin", period_origin, "must be finite");
  if (!(period_length >= 0.0) || !std::isfinite(period_length))
    refuse("period_length", period_length, "must be finite and >= 0 (0 disables it)");
}

}  // namespace granular
