#include "protocol/deposition.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include "geometry/period.hpp"
#include "geometry/shape.hpp"

namespace granular {

namespace {

// Added to every landing height, relative to the falling grain's size. The landing height is
// exact up to rounding of the coordinates (~1e-16 of the sample height) and the narrow phase
// rounds the same way; 1e-9 of a grain stays far above both even for the smallest grain
// (0.05 at S = 0.95) in a sample a thousand sizes high, and far below any gap that matters.
constexpr double kClearance = 1e-9;

constexpr int kMaxTrials = 10000;

// A placed grain as the drop needs it: centre, core half-vector (half-length times axis),
// radius and half-extents of its bounding box.
struct Body {
  double x, y;
  Vec2 half_core;
  double r;
  double ex, ey;  // half-width and half-height of the bounding box
};

// SplitMix64 finaliser: turns the user's seed into an unrelated generator seed, so that the
// deposition's stream is not the one draw_grains makes from the same seed.
std::uint64_t mix_seed(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

constexpr double kNone = -std::numeric_limits<double>::infinity();

// Highest y at which a point (0, y) is within `radius` of the segment [a, b] (the top of the
// capsule along the vertical line x = 0), or kNone when the line misses the capsule. The
// capsule is the union of the two end disks and the rectangle the segment sweeps along its
// normal; the rectangle's upper boundary is the segment offset by radius along the upward
// normal, its sides lie inside the end disks.
double band_top(const Vec2& a, const Vec2& b, double radius) {
  const Vec2 e = b - a;
  if (e.x() == 0.0) return kNone;  // vertical or degenerate: the end disks cover it
  Vec2 n = perp(e) / e.norm();
  if (n.y() < 0.0) n = -n;
  const Vec2 a2 = a + radius * n, b2 = b + radius * n;
  if (a2.x() == b2.x()) return kNone;
  if (std::min(a2.x(), b2.x()) > 0.0 || std::max(a2.x(), b2.x()) < 0.0) return kNone;
  const double t = (0.0 - a2.x()) / (b2.x() - a2.x());
  return a2.y() + t * (b2.y() - a2.y());
}

double disk_top(const Vec2& p, double radius) {
  const double dx = p.x();
  if (std::abs(dx) > radius) return kNone;
  return p.y() + std::sqrt(radius * radius - dx * dx);
}

// The top of the heights at which grain G, on the vertical line x = 0 with core half-vector
// g, overlaps obstacle O (centre c relative to that line, core half-vector o): G's centre then
// lies within R = rG + rO of the parallelogram c + s o - t g, s, t in [-1, 1]. The top of that
// rounded parallelogram along the line is the highest top of its four edges' capsules, since
// the points of its boundary are within R of the boundary of the parallelogram.
double obstacle_top(const Vec2& c, const Vec2& o, const Vec2& g, double radius) {
  const Vec2 v[4] = {c + o + g, c + o - g, c - o - g, c - o + g};
  double top = kNone;
  for (const Vec2& p : v)
    top = std::max(top, disk_top(p, radius));
  for (int k = 0; k < 4; ++k)
    top = std::max(top, band_top(v[k], v[(k + 1) % 4], radius));
  return top;
}

[[noreturn]] void invalid(const std::string& what, double got) {
  std::ostringstream os;
  os.precision(17);
  os << "deposition: " << what << " (got " << got << ")";
  throw std::invalid_argument(os.str());
}

// Columns of the box in x, each listing the grains whose bounding box reaches into it, sorted
// by the top of their box. A falling grain scans the columns it spans from the top down and
// stops as soon as the tops are too low to hold it above its best landing height so far, so it
// looks at the surface layer only.
class Columns {
 public:
  Columns(double period, double width_hint, std::size_t grains) {
    const double max_columns = static_cast<double>(std::max<std::size_t>(grains, 1));
    count_ =
        static_cast<std::int64_t>(std::clamp(std::floor(period / width_hint), 1.0, max_columns));
    width_ = period / static_cast<double>(count_);
    cols_.resize(static_cast<std::size_t>(count_));
  }

  // Calls visit(entry) for the grains of the columns that [lo, hi] reaches into, highest top
  // first in each column, while keep_going(top) holds.
  template <typename Visit, typename KeepGoing>
  void scan(double lo, double hi, Visit visit, KeepGoing keep_going) const {
    const auto [c0, n] = range(lo, hi);
    for (std::int64_t k = 0; k < n; ++k) {
      const auto& col = cols_[index(c0 + k)];
      for (auto it = col.rbegin(); it != col.rend() && keep_going(it->top); ++it)
        visit(it->id);
    }
  }

  void insert(double lo, double hi, double top, std::uint32_t id) {
    const auto [c0, n] = range(lo, hi);
    for (std::int64_t k = 0; k < n; ++k) {
      auto& col = cols_[index(c0 + k)];
      // New grains land near the top of the pile: search from the back.
      auto it = col.end();
      while (it != col.begin() && (it - 1)->top > top)
        --it;
      col.insert(it, Entry{top, id});
    }
  }

 private:
  struct Entry {
    double top;
    std::uint32_t id;
  };

  // First (unwrapped) column and number of columns covering [lo, hi]; every column at most
  // once.
  std::pair<std::int64_t, std::int64_t> range(double lo, double hi) const {
    const auto c0 = static_cast<std::int64_t>(std::floor(lo / width_));
    const auto c1 = static_cast<std::int64_t>(std::floor(hi / width_));
    return {c0, std::min(c1 - c0 + 1, count_)};
  }

  std::size_t index(std::int64_t c) const {
    return static_cast<std::size_t>(((c % count_) + count_) % count_);
  }

  std::int64_t count_;
  double width_;
  std::vector<std::vector<Entry>> cols_;
};

}  // namespace

double total_area(const std::vector<GrainDraw>& grains) {
  double a = 0.0;
  for (const GrainDraw& g : grains)
    a += rcr_area(g.d, g.lambda);
  return a;
}

double solid_fraction(const Deposit& deposit) {
  double a = 0.0;
  for (const PlacedGrain& g : deposit.grains)
    a += rcr_area(g.d, g.lambda);
  return a / (deposit.period * deposit.height);
}

double suggested_period(const std::vector<GrainDraw>& grains, double aspect) {
  if (grains.empty()) throw std::invalid_argument("deposition: the sample has no grains");
  if (!(aspect > 0.0 && std::isfinite(aspect))) invalid("aspect must be positive", aspect);
  double longest = 0.0;
  for (const GrainDraw& g : grains)
    longest = std::max(longest, g.lambda * g.d);
  // period * height = area / 0.8 and period = aspect * height. The engine needs every grain
  // shorter than half the period, and the compression's barostat shrinks the period by 10 to
  // 30 %: 3 longest grains leave room for that (2.2 did not: small samples of elongated grains,
  // whose period this floor sets, ended their compression with the broad phase's refusal).
  const double packed = std::sqrt(aspect * total_area(grains) / 0.8);
  return std::max(packed, 3.0 * longest);
}

Deposit deposit_grains(const std::vector<GrainDraw>& grains, double period, std::uint64_t seed,
                       int trials) {
  if (!(period > 0.0 && std::isfinite(period))) invalid("period must be positive", period);
  if (trials < 1 || trials > kMaxTrials) invalid("trials must be in [1, 10000]", trials);
  if (grains.size() > std::numeric_limits<std::uint32_t>::max())
    throw std::invalid_argument("deposition: too many grains");
  for (const GrainDraw& g : grains) {
    if (!(g.d > 0.0 && std::isfinite(g.d))) invalid("grain size d must be positive", g.d);
    if (!(g.lambda >= 1.0 && std::isfinite(g.lambda)))
      invalid("grain elongation lambda must be >= 1", g.lambda);
    // With every grain shorter than half the period, two grains can meet through one image
    // only (their half-widths add up to less than half a period): the minimum image.
    if (!(g.lambda * g.d < 0.5 * period))
      invalid("every grain must be shorter than half the period; grain length", g.lambda * g.d);
  }

  const std::size_t n = grains.size();
  std::mt19937_64 rng(mix_seed(seed));
  const Period per{0.0, period};

  // Orientations by input index, then the drop order, then one x per drop.
  std::vector<Body> bodies(n);
  Deposit out;
  out.period = period;
  out.height = 0.0;
  out.grains.resize(n);
  double width_sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double angle = std::numbers::pi * uniform01(rng);
    const double h = 0.5 * (grains[i].lambda - 1.0) * grains[i].d;
    const double r = 0.5 * grains[i].d;
    Body& b = bodies[i];
    b.half_core = h * direction(angle);
    b.r = r;
    b.ex = std::abs(b.half_core.x()) + r;
    b.ey = std::abs(b.half_core.y()) + r;
    width_sum += 2.0 * b.ex;
    out.grains[i] = {Vec2::Zero(), angle, grains[i].d, grains[i].lambda};
  }
  std::vector<std::uint32_t> order(n);
  for (std::size_t i = 0; i < n; ++i)
    order[i] = static_cast<std::uint32_t>(i);
  shuffle_in_place(order, rng);

  // Columns about as wide as a typical grain: a grain then spans a few and a column's surface
  // layer holds a few grains.
  Columns columns(period, n > 0 ? width_sum / static_cast<double>(n) : period, n);
  std::vector<std::uint64_t> seen(n, 0);  // the trial of the last visit, to visit once
  std::uint64_t visit = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint32_t id = order[k];
    Body& g = bodies[id];
    // The landing height of g dropped at x, or any height >= cutoff once it is known to be
    // that high (such a drop is not kept).
    auto land = [&](double x, std::uint64_t stamp, double cutoff) {
      double best = g.ey;  // resting on the floor
      // A little wider than the box, so an obstacle touching it at a column edge is not missed
      // through rounding of the column index.
      const double pad = 1e-9 * g.ex;
      columns.scan(
          x - g.ex - pad, x + g.ex + pad,
          [&](std::uint32_t j) {
            if (seen[j] == stamp) return;
            seen[j] = stamp;
            const Body& o = bodies[j];
            const double dx = per.min_image(o.x - x);
            if (std::abs(dx) > o.ex + g.ex) return;
            best = std::max(best, obstacle_top(Vec2(dx, o.y), o.half_core, g.half_core, o.r + g.r));
          },
          // G's lowest point is at y - ey: an obstacle whose box top is below best - ey cannot
          // hold G higher than best.
          [&](double top) { return top + g.ey > best && best < cutoff; });
      return best;
    };
    // The lowest of `trials` drops at random x (the first of equal ones).
    double best = std::numeric_limits<double>::infinity();
    for (int t = 0; t < trials; ++t) {
      const double x = per.wrap(period * uniform01(rng));
      const double y = land(x, ++visit, best);
      if (y < best) {
        best = y;
        g.x = x;
      }
    }
    g.y = best + kClearance * grains[id].d;
    columns.insert(g.x - g.ex, g.x + g.ex, g.y + g.ey, id);
    out.grains[id].position = Vec2(g.x, g.y);
    out.height = std::max(out.height, g.y + g.ey);
  }
  return out;
}

}  // namespace granular
