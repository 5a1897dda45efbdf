#include "engine/nlgs_anderson.hpp"

#include "engine/anderson_iteration.hpp"
#include "engine/hot_rows.hpp"
#include "engine/nlgs_kernel.hpp"

namespace granular {

namespace {

// The serial team: one member, every row its own, one chain of sums.
class SerialTeam {
 public:
  SerialTeam(std::span<SolverBody> bodies, std::span<SolverRow> rows, const Settings& settings,
             nlgs_detail::HotRows* hot)
      : bodies_(bodies),
        rows_(rows),
        omega_(settings.relaxation),
        // With hot rows the pair is unblocked (hot_rows.hpp says why).
        block_(!hot && nlgs_detail::sweeps_blocked(rows.size(), settings)
                   ? static_cast<std::size_t>(settings.sweep_block_rows)
                   : 0),
        settings_(settings),
        hot_(hot) {}

  SolverBody* bodies() { return bodies_.data(); }
  SolverRow* rows() { return rows_.data(); }

  // Blocked, the map is a blocked forward and a blocked backward sweep (four row passes), so
  // it stays one symmetric map. Tried and not kept: the map as one blocked forward sweep (two
  // passes, the mixing twice as often per pass): at 10 000 grains 500 passes and 0.321 s per
  // step, against 578 and 0.291 s for this map (6 steps of bench/solver_variants).
  // With hot rows (hot_rows.hpp) the map is the pair and the hot sweeps; its passes count the
  // hot visits in whole passes, rounded up, at most two per hot sweep.
  int pair_passes() const {
    return (block_ > 0 ? 4 : 2) + (hot_ ? 2 * nlgs_detail::kHotSweeps : 0);
  }
  int sweep_pair() {
    const bool select = hot_ && nlgs_detail::selects(maps_);
    if (select) hot_->remember(rows_);
    const int passes = plain_pair();
    if (!hot_) return passes;
    if (select) hot_->select(rows_, settings_.hot_row_fraction);
    ++maps_;
    const std::size_t visits = hot_->sweep(bodies_.data(), rows_.data(), omega_);
    return passes + static_cast<int>((visits + rows_.size() - 1) / rows_.size());
  }
  // The symmetric pair alone; returns its row passes.
  int plain_pair() {
    if (block_ > 0) {
      nlgs_detail::blocked_sweep(bodies_.data(), rows_.data(), 0, rows_.size(), true, omega_,
                                 block_);
      nlgs_detail::blocked_sweep(bodies_.data(), rows_.data(), 0, rows_.size(), false, omega_,
                                 block_);
    } else {
      sweep_pass(true);
      sweep_pass(false);
    }
    return block_ > 0 ? 4 : 2;
  }
  void sweep_pass(bool forward) {
    nlgs_detail::sweep(bodies_.data(), rows_.data(), 0, rows_.size(), forward, omega_);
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
  std::size_t block_;  // rows per block of a blocked sweep; 0 when unblocked
  const Settings& settings_;
  nlgs_detail::HotRows* hot_;  // null without hot rows
  int maps_ = 0;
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
  thread_local nlgs_detail::HotRows hot;
  const bool with_hot = settings.hot_row_fraction > 0.0;
  if (with_hot) hot.reset(rows, bodies);
  SerialTeam team(bodies, rows, settings, with_hot ? &hot : nullptr);
  return anderson_detail::iterate(team, vectors, settings);
}

}  // namespace granular
