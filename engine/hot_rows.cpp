#include "engine/hot_rows.hpp"

#include <algorithm>
#include <cmath>

#include "engine/nlgs_kernel.hpp"

namespace granular::nlgs_detail {

void HotRows::reset(std::span<const SolverRow> rows, std::span<const SolverBody> bodies) {
  const std::size_t n = rows.size(), nb = bodies.size();
  start_.assign(nb + 1, 0);
  for (const SolverRow& r : rows)
    ++start_[r.ba + 1], ++start_[r.bb + 1];
  for (std::size_t i = 0; i < nb; ++i)
    start_[i + 1] += start_[i];
  list_.resize(start_[nb]);
  fill_.assign(start_.begin(), start_.end() - 1);
  for (std::size_t k = 0; k < n; ++k) {
    list_[fill_[rows[k].ba]++] = std::uint32_t(k);
    list_[fill_[rows[k].bb]++] = std::uint32_t(k);
  }
  spreads_.resize(nb);
  for (std::size_t i = 0; i < nb; ++i) {
    const SolverBody& b = bodies[i];
    const bool moves = b.imx != 0.0 || b.imy != 0.0 || b.ii != 0.0;
    spreads_[i] = moves && start_[i + 1] - start_[i] <= std::uint32_t(kWallRows);
  }
  before_.resize(2 * n);
  change_.resize(n);
  order_.resize(n);
  hot_.reserve(n);  // select() allocates nothing (it may run inside a team's job)
  row_mark_.resize(n);
  body_mark_.resize(nb);
  hot_.clear();
}

void HotRows::remember(std::span<const SolverRow> rows) {
  for (std::size_t k = 0; k < rows.size(); ++k)
    before_[2 * k] = rows[k].rn, before_[2 * k + 1] = rows[k].rt;
}

void HotRows::select(std::span<const SolverRow> rows, double fraction) {
  const std::size_t n = rows.size(), nb = body_mark_.size();
  hot_.clear();
  if (n == 0 || !(fraction > 0.0)) return;
  fraction = std::min(fraction, 1.0);
  double total = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const double dn = rows[k].rn - before_[2 * k], dt = rows[k].rt - before_[2 * k + 1];
    change_[k] = rows[k].w.nn * dn * dn + rows[k].w.tt * dt * dt;
    total += change_[k];
  }
  // Nothing changed, or a change is not finite (the ranking below needs an order).
  if (!(total > 0.0) || !std::isfinite(total)) return;
  // The threshold: the change ranked at 1 - fraction.
  std::copy(change_.begin(), change_.end(), order_.begin());
  const auto q = std::min(n - 1, static_cast<std::size_t>(double(n) * (1.0 - fraction)));
  std::nth_element(order_.begin(), order_.begin() + std::ptrdiff_t(q), order_.end());
  const double threshold = order_[q];
  // Hot sweeps pay where the change is concentrated; where the largest rows carry less than
  // kHotShare of it, the map goes without them until the next selection.
  double top = 0.0;
  for (std::size_t k = 0; k < n; ++k)
    if (change_[k] >= threshold) top += change_[k];
  if (!(top >= kHotShare * total)) return;
  std::fill(body_mark_.begin(), body_mark_.end(), std::uint8_t(0));
  for (std::size_t k = 0; k < n; ++k) {
    const bool seed = change_[k] > 0.0 && change_[k] >= threshold;
    row_mark_[k] = seed;
    if (seed) body_mark_[rows[k].ba] = body_mark_[rows[k].bb] = 1;
  }
  for (std::size_t i = 0; i < nb; ++i) {
    if (!body_mark_[i] || !spreads_[i]) continue;
    for (std::uint32_t j = start_[i]; j < start_[i + 1]; ++j)
      row_mark_[list_[j]] = 1;
  }
  for (std::size_t k = 0; k < n; ++k)
    if (row_mark_[k]) hot_.push_back(std::uint32_t(k));
}

std::size_t HotRows::sweep(SolverBody* bodies, SolverRow* rows, double omega) const {
  for (int s = 0; s < kHotSweeps; ++s) {
    for (const std::uint32_t k : hot_)
      visit(bodies, rows[k], omega);
    for (auto it = hot_.rbegin(); it != hot_.rend(); ++it)
      visit(bodies, rows[*it], omega);
  }
  return 2 * std::size_t(kHotSweeps) * hot_.size();
}

}  // namespace granular::nlgs_detail
