// SimpleShear's checkpoint: everything needed to continue a run bit for bit, the world included.
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <istream>
#include <limits>
#include <ostream>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "protocol/simple_shear.hpp"

namespace granular {

namespace {

constexpr char kMagic[8] = {'G', 'R', 'N', 'S', 'H', 'E', 'A', 'R'};
// 2 adds the count of grains left unglued at the start of the shear and of the compression
// steps with the period at its floor; 1 is read as none of either.
// 3: the rows and the row sums carry the solve's own checks (SeriesRow::balance_yy and after);
// rows of 1 and 2 read NaN there, their sums zero.
constexpr std::uint32_t kVersion = 3;

// The row sums as versions 1 and 2 wrote them.
struct SumsV2 {
  double xx, yy, xy, yx, wall_x, wall_y;
  int samples;
};

template <class T>
void put(std::ostream& o, const T& v) {
  static_assert(std::is_trivially_copyable_v<T>);
  o.write(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <class T>
void get(std::istream& i, T& v, std::size_t bytes = sizeof(T)) {
  static_assert(std::is_trivially_copyable_v<T>);
  i.read(reinterpret_cast<char*>(&v), static_cast<std::streamsize>(bytes));
  if (!i) throw std::runtime_error("shear checkpoint: truncated");
}

// A value of the identity in a message: doubles to the last digit.
template <class T>
std::string shown(const T& v) {
  if constexpr (std::is_floating_point_v<T>) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", double(v));
    return buf;
  } else {
    return std::to_string(v);
  }
}

// The fields that identify the run a checkpoint belongs to.
template <class F>
void identity(const RunParams& p, F&& f) {
  f("particles", p.particles);
  f("seed", p.seed);
  f("size_span", p.size_span);
  f("lambda_min", p.lambda_min);
  f("lambda_max", p.lambda_max);
  f("time_step", p.time_step);
  f("inertial_number", p.inertial_number);
  f("pressure", p.pressure);
  f("friction", p.friction);
  f("wall_friction", p.wall_friction);
}

}  // namespace

void SimpleShear::save_checkpoint(std::ostream& out) const {
  out.write(kMagic, sizeof kMagic);
  put(out, kVersion);
  identity(params_, [&](const char*, const auto& v) { put(out, v); });
  put(out, bottom_);
  put(out, top_);
  put(out, bottom_wall_);
  put(out, top_wall_);
  put(out, grain_area_);
  put(out, mean_size_);
  put(out, shear_rate_);
  put(out, wall_velocity_);
  put(out, h0_);
  put(out, shear_step_);
  put(out, phase_);
  put(out, compression_);
  put(out, sums_);
  put(out, static_cast<std::uint64_t>(series_.size()));
  for (const SeriesRow& r : series_)
    put(out, r);
  put(out, static_cast<std::int32_t>(unglued_));
  put(out, period_floor_steps_);
  world_.save(out);
  if (!out) throw std::runtime_error("shear checkpoint: write failed");
}

namespace {

// The header: magic, version and the run's identity. Returns the version.
std::uint32_t read_header(std::istream& in, const RunParams& params) {
  char magic[sizeof kMagic];
  in.read(magic, sizeof magic);
  if (!in || std::memcmp(magic, kMagic, sizeof kMagic) != 0)
    throw std::runtime_error("shear checkpoint: not a granular shear checkpoint");
  std::uint32_t version = 0;
  get(in, version);
  if (version < 1 || version > kVersion)
    throw std::runtime_error("shear checkpoint: unsupported version " + std::to_string(version));
  std::string differs;
  identity(params, [&](const char* name, const auto& expected) {
    std::remove_cvref_t<decltype(expected)> v{};
    get(in, v);
    if (differs.empty() && std::memcmp(&v, &expected, sizeof v) != 0)
      differs = std::string(name) + " " + shown(v) + " where the run has " + shown(expected);
  });
  if (!differs.empty())
    throw std::runtime_error("shear checkpoint: made for other run parameters (" + differs + ")");
  return version;
}

}  // namespace

void SimpleShear::check_checkpoint_header(std::istream& in, const RunParams& params) {
  (void)read_header(in, params);
}

SimpleShear SimpleShear::load_checkpoint(std::istream& in, const RunParams& params) {
  const std::uint32_t version = read_header(in, params);
  BodyId bottom, top;
  ContactorId bw, tw;
  get(in, bottom);
  get(in, top);
  get(in, bw);
  get(in, tw);
  double area, mean, rate, vel, h0;
  std::int64_t step;
  ShearPhase phase;
  CompressionReport comp;
  get(in, area);
  get(in, mean);
  get(in, rate);
  get(in, vel);
  get(in, h0);
  get(in, step);
  get(in, phase);
  get(in, comp);
  Sums sums;
  if (version >= 3) {
    get(in, sums);
  } else {
    SumsV2 old;
    get(in, old);
    sums.xx = old.xx, sums.yy = old.yy, sums.xy = old.xy, sums.yx = old.yx;
    sums.wall_x = old.wall_x, sums.wall_y = old.wall_y, sums.samples = old.samples;
  }
  std::uint64_t rows = 0;
  get(in, rows);
  if (rows > (1ull << 26)) throw std::runtime_error("shear checkpoint: corrupt series length");
  std::vector<SeriesRow> series(rows);
  for (SeriesRow& r : series) {
    if (version >= 3) {
      get(in, r);
    } else {  // the fields before the solve's checks, which came last
      get(in, r, offsetof(SeriesRow, balance_yy));
      const double unknown = std::numeric_limits<double>::quiet_NaN();
      r.balance_yy = r.balance_xy = r.unbalanced_mean = r.unbalanced_max = unknown;
      r.capped_fraction = unknown;
    }
  }
  std::int32_t unglued = 0;
  std::int64_t period_floor_steps = 0;
  if (version >= 2) {
    get(in, unglued);
    get(in, period_floor_steps);
  }
  SimpleShear s(Resume{}, params, World::load(in));
  s.bottom_ = bottom;
  s.top_ = top;
  s.bottom_wall_ = bw;
  s.top_wall_ = tw;
  s.grain_area_ = area;
  s.mean_size_ = mean;
  s.shear_rate_ = rate;
  s.wall_velocity_ = vel;
  s.h0_ = h0;
  s.shear_step_ = step;
  s.phase_ = phase;
  s.compression_ = comp;
  s.sums_ = sums;
  s.series_ = std::move(series);
  s.unglued_ = unglued;
  s.period_floor_steps_ = period_floor_steps;
  // Run health is a function of the compression and the rows: replayed, not stored.
  if (s.phase_ != ShearPhase::Built && s.phase_ != ShearPhase::Compressed) {
    s.start_health();
    for (const SeriesRow& r : s.series_)
      if (s.health_.check_row(r)) s.phase_ = ShearPhase::Failed;
    if (s.phase_ == ShearPhase::Done) {
      s.health_.check_convergence(s.world_.stats().steps_not_converged, s.world_.stats().steps);
      s.health_.check_balance(s.steady_state());
    }
  }
  return s;
}

}  // namespace granular
