#include "engine/nlgs_anderson.hpp"

#include "engine/anderson_iteration.hpp"
#include "engine/nlgs_kernel.hpp"

namespace granular {

namespace {

// The serial team: one member, every row its own, one chain of sums.
class SerialTeam {
 public:
  SerialTeam(std::span<SolverBody> bodies, std::span<SolverRow> rows, const Settings& settings)
      : bodies_(bodies), rows_(rows), omega_(settings.relaxation), settings_(settings) {}

  SolverBody* bodies() { return bodies_.data(); }
  SolverRow* rows() { return rows_.data(); }

  void sweep_pair() {
    nlgs_detail::sweep(bodies_.data(), rows_.data(), 0, rows_.size(), true, omega_);
    nlgs_detail::sweep(bodies_.data(), rows_.data(), 0, rows_.size(), false, omega_);
  }
  void sweep_forward() {
    nlgs_detail::sweep(bodies_.data(), rows_.data(), 0, rows_.size(), true, omega_);
  }
  template <class F>
  void own_rows(F&& f) {
    f(std::size_t(0), rows_.size());
  }
  template <class F>
  void own_rows_by_group(F&& f) {
    f(std::size_t(0), rows_.size());
  }
  void sum(double*, int) {}
  NlgsResult check() { return nlgs_detail::check_all(bodies_.data(), rows_, settings_); }

 private:
  std::span<SolverBody> bodies_;
  std::span<SolverRow> rows_;
  double omega_;
  const Settings& settings_;
};

}  // namespace

NlgsResult solve_nlgs_anderson(std::span<SolverBody> bodies, std::span<SolverRow> rows,
                               const Settings& settings) {
  if (rows.empty()) {
    NlgsResult none;
    none.converged = true;
    return none;
  }
  // Kept per thread between steps, so a step allocates nothing once sizes settle.
  thread_local anderson_detail::Vectors vectors;
  vectors.resize(rows.size(), settings.anderson_memory);
  SerialTeam team(bodies, rows, settings);
  return anderson_detail::iterate(team, vectors, settings);
}

}  // namespace granular
