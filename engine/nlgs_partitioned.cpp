#include "engine/nlgs_partitioned.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "engine/anderson_iteration.hpp"
#include "engine/hot_rows.hpp"
#include "engine/nlgs_kernel.hpp"

namespace granular {

namespace {

constexpr std::uint32_t kNoCopy = std::numeric_limits<std::uint32_t>::max();

inline bool fixed(const SolverBody& b) {
  return b.imx == 0.0 && b.imy == 0.0 && b.ii == 0.0;
}

using nlgs_detail::sweep;

// One member of the team in one solve: its groups of rows, the meetings of a sweep, its share
// of the convergence check and of the Anderson iteration's sums (the Team of
// anderson_iteration.hpp).
class Member {
 public:
  struct Shared {
    ThreadTeam& team;
    SolverBody* bodies;
    SolverRow* rows;
    std::uint32_t row_count;
    const std::vector<std::uint32_t>& group_start;  // 2T + 2 offsets: strips, interfaces, rest
    bool any_interface, any_rest;
    std::vector<nlgs_detail::CheckSums>& partial_checks;  // 2T: two sets, used alternately
    std::vector<double>& partial_sums;                    // 2T slots of kSumStride
    const Settings& settings;
    nlgs_detail::HotRows* hot;  // T of them, one per member's strip; null without hot rows
  };
  static constexpr std::size_t kSumStride = 1 + 2 * anderson_detail::kMaxMemory;

  Member(const Shared& s, int t)
      : s_(s), t_(t), T_(s.team.size()), hot_(s.hot ? s.hot + t : nullptr) {}

  SolverBody* bodies() { return s_.bodies; }
  SolverRow* rows() { return s_.rows; }

  // One sweep, in the order [strips | interfaces | rest] forward and its reverse backward.
  void sweep_once(bool forward) {
    if (forward) {
      phase(Strip, true);
      phase(Interface, true);
      phase(Rest, true);
    } else {
      phase(Rest, false);
      phase(Interface, false);
      phase(Strip, false);
    }
  }
  // With hot rows (hot_rows.hpp) each member marks and sweeps its own strip's rows after the
  // pair: they touch only the member's own bodies (and its copies of the fixed ones), and the
  // backward sweep ends on the strip, so the hot sweeps need no meeting. Interface and rest rows
  // are never hot. The passes count every member's hot visits, combined on the selecting map
  // (the marked sets change only then), so every member takes the same decisions.
  int pair_passes() const { return 2 + (hot_ ? 2 * nlgs_detail::kHotSweeps : 0); }
  int sweep_pair() {
    if (!hot_) {
      sweep_once(true);
      sweep_once(false);
      return 2;
    }
    const std::span<SolverRow> mine(s_.rows + begin(strip()), end(strip()) - begin(strip()));
    const bool select = nlgs_detail::selects(maps_);
    if (select) hot_->remember(mine);
    sweep_once(true);
    sweep_once(false);
    if (select) {
      hot_->select(mine, s_.settings.hot_row_fraction);
      double visits = 2.0 * nlgs_detail::kHotSweeps * double(hot_->marked().size());
      sum(&visits, 1);
      hot_passes_ = static_cast<int>(std::ceil(visits / double(s_.row_count)));
    }
    ++maps_;
    hot_->sweep(s_.bodies, mine.data(), s_.settings.relaxation);
    return 2 + hot_passes_;
  }
  void sweep_pass(bool forward) { sweep_once(forward); }

  // The rows this member sweeps: its strip, its interface and (member 0) the rest. After a
  // sweep each of them was last written by this member, so reading them needs no meeting.
  template <class F>
  void own_rows(F&& f) {
    f(begin(strip()), end(strip()));
    if (s_.any_interface) f(begin(interface()), end(interface()));
    if (s_.any_rest && t_ == 0) f(begin(rest()), end(rest()));
  }
  // The same rows, group by group with the meetings of a sweep, and one meeting after, so the
  // bodies they write are never written by two members at once. The members come from a
  // meeting (sum), so the strips need none before them.
  template <class F>
  void own_rows_by_group(F&& f) {
    f(begin(strip()), end(strip()));
    if (s_.any_interface) {
      s_.team.barrier();
      f(begin(interface()), end(interface()));
    }
    if (s_.any_rest) {
      s_.team.barrier();
      if (t_ == 0) f(begin(rest()), end(rest()));
    }
    s_.team.barrier();
    last_ = None;
  }

  // v[0..n) summed over the members, in member order on every member: one result.
  void sum(double* v, int n) {
    double* slots = s_.partial_sums.data() + (sums_ & 1) * std::size_t(T_) * kSumStride;
    ++sums_;
    std::copy(v, v + n, slots + std::size_t(t_) * kSumStride);
    s_.team.barrier();
    for (int i = 0; i < n; ++i) {
      double total = 0.0;
      for (int m = 0; m < T_; ++m)
        total += slots[std::size_t(m) * kSumStride + std::size_t(i)];
      v[i] = total;
    }
  }

  // The check reads every body and changes none: each member takes a slice of the rows.
  NlgsResult check() {
    nlgs_detail::CheckSums* partial = s_.partial_checks.data() + (checks_ & 1) * std::size_t(T_);
    ++checks_;
    s_.team.barrier();
    last_ = None;
    const auto ut = static_cast<std::uint64_t>(t_);
    const auto lo = static_cast<std::uint32_t>(std::uint64_t(s_.row_count) * ut / T_),
               hi = static_cast<std::uint32_t>(std::uint64_t(s_.row_count) * (ut + 1) / T_);
    partial[t_] = {};
    nlgs_detail::accumulate_check(s_.bodies, s_.rows + lo, s_.rows + hi, partial[t_]);
    s_.team.barrier();
    // Every member combines the same partial sums in the same order: one decision.
    nlgs_detail::CheckSums sums;
    for (int m = 0; m < T_; ++m)
      sums.add(partial[m]);
    return nlgs_detail::finish_check(sums, s_.settings);
  }

  // Plain NLGS: symmetric sweeps, a check every check_every.
  NlgsResult nlgs() {
    const Settings& settings = s_.settings;
    int done = 0;
    while (true) {
      const int block = std::min(settings.check_every, settings.max_iterations - done);
      for (int s = 0; s < block; ++s, ++done)
        sweep_once((done & 1) == 0);
      NlgsResult res = check();
      res.iterations = done;
      if (res.converged || done >= settings.max_iterations) return res;
    }
  }

 private:
  enum Phase { None, Strip, Interface, Rest };

  std::size_t strip() const { return std::size_t(t_); }
  std::size_t interface() const { return std::size_t(T_ + t_); }
  std::size_t rest() const { return std::size_t(2 * T_); }
  std::size_t begin(std::size_t g) const { return s_.group_start[g]; }
  std::size_t end(std::size_t g) const { return s_.group_start[g + 1]; }

  // Every member takes the same sequence of phases, so they agree on every meeting.
  void phase(Phase p, bool forward) {
    if (p == Interface && !s_.any_interface) return;
    if (p == Rest && !s_.any_rest) return;
    // A strip follows a strip on the same thread's own bodies, and the rest follows the rest
    // on thread 0 alone: no meeting needed between those.
    if (last_ != None && !(last_ == p && p != Interface)) s_.team.barrier();
    last_ = p;
    const std::size_t g = p == Strip ? strip() : p == Interface ? interface() : rest();
    if (p == Rest && t_ != 0) return;
    sweep(s_.bodies, s_.rows, begin(g), end(g), forward, s_.settings.relaxation);
  }

  const Shared& s_;
  int t_, T_;
  nlgs_detail::HotRows* hot_;  // this member's, null without hot rows
  int maps_ = 0, hot_passes_ = 0;
  Phase last_ = None;
  std::uint64_t checks_ = 0, sums_ = 0;
};

}  // namespace

PartitionedNlgs::PartitionedNlgs(int threads) : team_(threads) {
  if (threads < 2)
    throw std::invalid_argument("partitioned NLGS: threads " + std::to_string(threads) +
                                " must be >= 2 (one thread takes the serial sweep)");
  stats_.threads = threads;
}

void PartitionedNlgs::partition(std::span<const SolverBody> bodies, std::span<const SolverRow> rows,
                                std::span<const double> body_x,
                                std::span<const std::uint8_t> body_kind,
                                std::span<const double> row_x, double period_origin,
                                double period_length) {
  const int T = team_.size();
  const std::size_t nb = bodies.size(), nr = rows.size();
  const bool periodic = period_length > 0.0;

  // The x range the strips cover: the period, or the ordinary bodies' extent.
  double x0 = period_origin, extent = period_length;
  if (!periodic) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::size_t b = 0; b < nb; ++b)
      if (body_kind[b] == 0) {
        lo = std::min(lo, body_x[b]);
        hi = std::max(hi, body_x[b]);
      }
    x0 = std::isfinite(lo) ? lo : 0.0;
    extent = std::isfinite(lo) && hi > lo ? hi - lo : 1.0;
  }
  // Strips with equal numbers of contacts (a body weighs its contacts), from a histogram along
  // x: equal widths would leave one thread with 20 % more work in a 1 000-grain box.
  const std::size_t bins = 64 * std::size_t(T);
  const double bin_width = extent / double(bins);
  bin_.resize(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    // A non-finite x (a diverged body) must not index out of range: it goes to bin 0.
    const double u = std::floor((body_x[b] - x0) / bin_width);
    bin_[b] =
        std::isfinite(u) ? static_cast<std::uint32_t>(std::clamp(u, 0.0, double(bins - 1))) : 0u;
  }
  auto ordinary = [&](std::uint32_t b) { return body_kind[b] == 0 && !fixed(bodies[b]); };
  weight_.assign(bins, 0);
  for (const SolverRow& r : rows) {
    if (ordinary(r.ba)) ++weight_[bin_[r.ba]];
    if (ordinary(r.bb)) ++weight_[bin_[r.bb]];
  }
  strip_of_bin_.resize(bins);
  boundary_.assign(std::size_t(T), x0);  // boundary_[k]: where strip k starts
  {
    double total = 0.0, sum = 0.0;
    for (const std::uint32_t w : weight_)
      total += w;
    int strip = 0;
    for (std::size_t i = 0; i < bins; ++i) {
      // Bin i goes to the strip its middle weight falls in.
      const double middle = sum + 0.5 * weight_[i];
      while (strip + 1 < T && middle >= total * (strip + 1) / T) {
        ++strip;
        boundary_[std::size_t(strip)] = x0 + double(i) * bin_width;
      }
      strip_of_bin_[i] = static_cast<std::uint8_t>(strip);
      sum += weight_[i];
    }
  }
  zone_.resize(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    if (fixed(bodies[b]))
      zone_[b] = kBodyFixed;
    else if (body_kind[b] != 0)
      zone_[b] = kBodySpread;
    else
      zone_[b] = strip_of_bin_[bin_[b]];
  }
  // Periodic distance from x to a boundary.
  auto distance = [&](double x, double at) {
    double d = std::abs(x - at);
    if (periodic) d = std::min(d, std::abs(period_length - d));
    return d;
  };

  // Groups: strips 0..T-1, interfaces T..2T-1, the rest 2T.
  const std::uint32_t rest = 2u * static_cast<std::uint32_t>(T);
  claimed_.assign(nb, 0);
  group_of_.resize(nr);
  for (std::size_t k = 0; k < nr; ++k) {
    const std::uint32_t a = rows[k].ba, b = rows[k].bb;
    const std::uint8_t za = zone_[a], zb = zone_[b];
    std::uint32_t g = rest;
    if (za == kBodySpread || zb == kBodySpread) {
      g = rest;
    } else if (za == kBodyFixed || zb == kBodyFixed || za == zb) {
      // A fixed body never changes: the contact belongs to its moving body's strip.
      const std::uint8_t z = za == kBodyFixed ? zb : za;
      g = z == kBodyFixed ? rest : z;
    } else {
      // Interface i lies between strip i and strip i + 1 (mod T when periodic), where strip
      // i + 1 starts. With two strips in a period both interfaces join strips 0 and 1: the
      // nearer boundary decides.
      const int lo = std::min(za, zb), hi = std::max(za, zb);
      const bool up = hi == lo + 1;                          // interface lo
      const bool wrap = periodic && lo == 0 && hi == T - 1;  // interface T - 1 (the seam)
      int i = -1;
      if (up && wrap)
        i = distance(row_x[k], boundary_[std::size_t(hi)]) <= distance(row_x[k], x0) ? lo : hi;
      else if (up)
        i = lo;
      else if (wrap)
        i = hi;
      // Two interfaces sharing a body would race: the second one's contact waits for group 3.
      const auto mark = static_cast<std::uint16_t>(i + 1);
      if (i >= 0 && (claimed_[a] == 0 || claimed_[a] == mark) &&
          (claimed_[b] == 0 || claimed_[b] == mark)) {
        claimed_[a] = claimed_[b] = mark;
        g = static_cast<std::uint32_t>(T + i);
      }
    }
    group_of_[k] = g;
  }

  // Rows in group order (a stable counting sort: each group keeps the rows' order).
  group_start_.assign(rest + 2, 0);
  for (std::size_t k = 0; k < nr; ++k)
    ++group_start_[group_of_[k] + 1];
  for (std::size_t g = 1; g < group_start_.size(); ++g)
    group_start_[g] += group_start_[g - 1];
  order_.resize(nr);
  cursor_.assign(group_start_.begin(), group_start_.end() - 1);
  for (std::size_t k = 0; k < nr; ++k)
    order_[cursor_[group_of_[k]]++] = static_cast<std::uint32_t>(k);

  // Bodies, renumbered so that each thread's bodies lie together: strip 0, strip 1, ..., the
  // spread bodies, the fixed ones, then per helper thread a copy of every fixed body (so that no
  // two threads write the same body, even with zero effect). Blocks are kPad bodies apart: two
  // threads never write the same cache line (bodies of neighbouring strips interleave in the
  // caller's numbering, and sharing lines made the sweep on two threads slower than on one).
  constexpr std::uint32_t kPad = 2;  // 2 x 48 bytes >= one 64-byte line
  const std::uint32_t classes = static_cast<std::uint32_t>(T) + 2;  // strips, spread, fixed
  auto class_of = [&](std::uint8_t z) -> std::uint32_t {
    return z == kBodySpread ? std::uint32_t(T) : z == kBodyFixed ? std::uint32_t(T) + 1 : z;
  };
  cursor_.assign(classes, 0);
  for (std::size_t b = 0; b < nb; ++b)
    ++cursor_[class_of(zone_[b])];
  std::uint32_t next = 0;
  for (std::uint32_t c = 0; c < classes; ++c) {
    const std::uint32_t count = cursor_[c];
    cursor_[c] = next;
    next += count + kPad;
  }
  new_index_.resize(nb);
  fixed_copy_.assign(nb, kNoCopy);
  std::uint32_t fixed_count = 0;
  for (std::size_t b = 0; b < nb; ++b) {
    new_index_[b] = cursor_[class_of(zone_[b])]++;
    if (zone_[b] == kBodyFixed) fixed_copy_[b] = fixed_count++;
  }
  const std::uint32_t copies_start = next;
  const std::uint32_t copy_stride = fixed_count + kPad;
  work_bodies_.assign(copies_start + std::size_t(T - 1) * copy_stride, SolverBody{});
  for (std::size_t b = 0; b < nb; ++b) {
    work_bodies_[new_index_[b]] = bodies[b];
    if (fixed_copy_[b] != kNoCopy)
      for (int t = 1; t < T; ++t)
        work_bodies_[copies_start + std::size_t(t - 1) * copy_stride + fixed_copy_[b]] = bodies[b];
  }

  work_rows_.resize(nr);
  for (std::size_t j = 0; j < nr; ++j) {
    SolverRow r = rows[order_[j]];
    const std::uint32_t g = group_of_[order_[j]];
    const int t = g < rest ? static_cast<int>(g % static_cast<std::uint32_t>(T)) : 0;
    auto map = [&](std::uint32_t b) {
      if (t > 0 && fixed_copy_[b] != kNoCopy)
        return static_cast<std::uint32_t>(copies_start + std::size_t(t - 1) * copy_stride +
                                          fixed_copy_[b]);
      return new_index_[b];
    };
    r.ba = map(r.ba);
    r.bb = map(r.bb);
    work_rows_[j] = r;
  }

  stats_.strip_rows.assign(std::size_t(T), 0);
  stats_.interface_rows.assign(std::size_t(T), 0);
  for (int t = 0; t < T; ++t) {
    stats_.strip_rows[std::size_t(t)] = int(group_start_[std::size_t(t) + 1] - group_start_[t]);
    stats_.interface_rows[std::size_t(t)] =
        int(group_start_[std::size_t(T + t) + 1] - group_start_[std::size_t(T + t)]);
  }
  stats_.rest_rows = int(group_start_[rest + 1] - group_start_[rest]);
}

NlgsResult PartitionedNlgs::solve(std::span<SolverBody> bodies, std::span<SolverRow> rows,
                                  std::span<const double> body_x,
                                  std::span<const std::uint8_t> body_kind,
                                  std::span<const double> row_x, double period_origin,
                                  double period_length, const Settings& settings) {
  if (body_x.size() != bodies.size() || body_kind.size() != bodies.size() ||
      row_x.size() != rows.size())
    throw std::invalid_argument("partitioned NLGS: " + std::to_string(body_x.size()) + " x, " +
                                std::to_string(body_kind.size()) + " kinds for " +
                                std::to_string(bodies.size()) + " bodies, " +
                                std::to_string(row_x.size()) + " x for " +
                                std::to_string(rows.size()) + " rows");
  for (std::size_t b = 0; b < body_kind.size(); ++b)
    if (body_kind[b] != 0 && body_kind[b] != kBodySpread)
      throw std::invalid_argument("partitioned NLGS: body " + std::to_string(b) + " has kind " +
                                  std::to_string(int(body_kind[b])) +
                                  " (0 or kBodySpread expected)");
  NlgsResult result;
  if (rows.empty()) {
    result.converged = true;
    return result;
  }
  partition(bodies, rows, body_x, body_kind, row_x, period_origin, period_length);

  const int T = team_.size();
  const auto rest = static_cast<std::size_t>(2 * T);
  const bool anderson = settings.solver == ContactSolver::Anderson;
  if (anderson) anderson_.resize(work_rows_.size(), settings.anderson_memory);
  partial_.resize(2 * std::size_t(T));
  partial_sums_.resize(2 * std::size_t(T) * Member::kSumStride);
  const bool with_hot = anderson && settings.hot_row_fraction > 0.0;
  if (with_hot) hot_.resize(std::size_t(T));
  const Member::Shared shared{team_,
                              work_bodies_.data(),
                              work_rows_.data(),
                              static_cast<std::uint32_t>(work_rows_.size()),
                              group_start_,
                              group_start_[rest] > group_start_[std::size_t(T)],
                              group_start_[rest + 1] > group_start_[rest],
                              partial_,
                              partial_sums_,
                              settings,
                              with_hot ? hot_.data() : nullptr};
  team_.run([&](int t) {
    // Each member prepares its own strip's hot rows (it reads the rows and bodies only).
    if (with_hot) {
      const std::size_t lo = group_start_[std::size_t(t)], hi = group_start_[std::size_t(t) + 1];
      hot_[std::size_t(t)].reset(std::span<const SolverRow>(work_rows_.data() + lo, hi - lo),
                                 work_bodies_);
    }
    Member member(shared, t);
    const NlgsResult res =
        anderson ? anderson_detail::iterate(member, anderson_, settings) : member.nlgs();
    if (t == 0) result = res;
  });

  for (std::size_t b = 0; b < bodies.size(); ++b)
    bodies[b] = work_bodies_[new_index_[b]];
  for (std::size_t j = 0; j < work_rows_.size(); ++j) {
    rows[order_[j]].rn = work_rows_[j].rn;
    rows[order_[j]].rt = work_rows_[j].rt;
  }
  return result;
}

}  // namespace granular
