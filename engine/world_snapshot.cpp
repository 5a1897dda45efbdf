// Snapshots of a World: every field that the next steps read, written as raw little-endian
// bytes so a loaded world continues bit for bit. Derived data (contactor poses, the neighbour
// list, solver scratch arrays) is not stored: it is rebuilt at the next step, and the neighbour
// list's validity rule makes the rebuild invisible in the results (neighbour_list.hpp).
#include <cstddef>
#include <cstring>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "engine/world.hpp"

namespace granular {

namespace {

constexpr char kMagic[8] = {'G', 'R', 'N', 'W', 'O', 'R', 'L', 'D'};
// 3: the contact solver and the Anderson memory after the settings (2 is still read, as NLGS).
// 4: the step report's unbalanced forces (3 and 2 are still read, with them at 0).
// 5: the blocked sweep's rows per block after the Anderson memory (4 and older are read with
// 0, the schedule they were made with, so a loaded world goes on as it began).
// 6: the hot-row fraction after the rows per block (5 and older are read with 0).
constexpr std::uint32_t kVersion = 6;

// Types written as their bytes: trivially copyable ones, and Eigen's fixed 2-vector (two
// doubles, whose copy constructor merely hides that).
template <class T>
constexpr bool kRaw = std::is_trivially_copyable_v<T> || std::is_same_v<T, Vec2>;

class Writer {
 public:
  explicit Writer(std::ostream& out) : out_(out) {}
  template <class T>
  void pod(const T& v) {
    static_assert(kRaw<T>);
    out_.write(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  template <class T>
  void vec(const std::vector<T>& v) {
    static_assert(kRaw<T>);
    pod(static_cast<std::uint64_t>(v.size()));
    if (!v.empty()) out_.write(reinterpret_cast<const char*>(v.data()), sizeof(T) * v.size());
  }
  void check() {
    if (!out_) throw std::runtime_error("world snapshot: write failed");
  }

 private:
  std::ostream& out_;
};

class Reader {
 public:
  explicit Reader(std::istream& in) : in_(in) {}
  template <class T>
  void pod(T& v) {
    static_assert(kRaw<T>);
    in_.read(reinterpret_cast<char*>(&v), sizeof(T));
    if (!in_) throw std::runtime_error("world snapshot: truncated");
  }
  // The first `n` bytes of `v`: a struct saved before fields were added at its end.
  template <class T>
  void prefix(T& v, std::size_t n) {
    static_assert(std::is_trivially_copyable_v<T>);
    in_.read(reinterpret_cast<char*>(&v), static_cast<std::streamsize>(n));
    if (!in_) throw std::runtime_error("world snapshot: truncated");
  }
  template <class T>
  void vec(std::vector<T>& v) {
    std::uint64_t n = 0;
    pod(n);
    if (n > (1ull << 32)) throw std::runtime_error("world snapshot: corrupt array length");
    v.resize(n);
    if (n > 0)
      in_.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(sizeof(T) * n));
    if (!in_) throw std::runtime_error("world snapshot: truncated");
  }

 private:
  std::istream& in_;
};

// Settings without the friction table (which holds a vector), field by field.
template <class IO, class S>
void settings_fields(IO& io, S& s) {
  io.pod(s.time_step);
  io.pod(s.theta);
  io.pod(s.tolerance);
  io.pod(s.max_iterations);
  io.pod(s.check_every);
  io.pod(s.relaxation);
  io.pod(s.norm);
  io.pod(s.warm_start_scale);
  io.pod(s.gravity);
  io.pod(s.alert_distance);
  io.pod(s.neighbour_skin);
  io.pod(s.period_origin);
  io.pod(s.period_length);
}

template <class IO, class B>
void body_fields(IO& io, B& b) {
  io.vec(b.position);
  io.vec(b.angle);
  io.vec(b.velocity);
  io.vec(b.angular_velocity);
  io.vec(b.mass);
  io.vec(b.inertia);
  io.vec(b.mode);
  io.vec(b.imposed);
  io.vec(b.force);
  io.vec(b.has_wall);
  io.vec(b.absorbed);
}

template <class IO, class C>
void contactor_fields(IO& io, C& c) {
  io.vec(c.kind);
  io.vec(c.radius);
  io.vec(c.half_length);
  io.vec(c.offset);
  io.vec(c.angle_offset);
  io.vec(c.material);
  io.vec(c.wall_side);
  io.vec(c.body);
  io.vec(c.origin);
}

template <class IO, class L>
void contact_fields(IO& io, L& l) {
  io.vec(l.key);
  io.vec(l.a);
  io.vec(l.b);
  io.vec(l.point);
  io.vec(l.normal);
  io.vec(l.gap);
  io.vec(l.branch_shift);
  io.vec(l.rn);
  io.vec(l.rt);
}

}  // namespace

void World::save(std::ostream& out) const {
  Writer w(out);
  out.write(kMagic, sizeof kMagic);
  w.pod(kVersion);
  settings_fields(w, settings_);
  w.pod(settings_.solver);
  w.pod(settings_.anderson_memory);
  w.pod(settings_.sweep_block_rows);
  w.pod(settings_.hot_row_fraction);
  const int n = settings_.friction.materials();
  w.pod(n);
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b)
      w.pod(settings_.friction.get(a, b));
  w.pod(period_.origin);
  w.pod(period_.length);
  w.pod(period_rate_);
  body_fields(w, bodies_);
  contactor_fields(w, contactors_);
  contact_fields(w, contacts_);
  w.pod(last_);
  w.pod(stats_);
  w.pod(time_);
  w.pod(dmin_);
  w.pod(has_rcr_);
  w.pod(force_general_);
  w.check();
}

World World::load(std::istream& in) {
  char magic[sizeof kMagic];
  in.read(magic, sizeof magic);
  if (!in || std::memcmp(magic, kMagic, sizeof kMagic) != 0)
    throw std::runtime_error("world snapshot: not a granular world snapshot");
  Reader r(in);
  std::uint32_t version = 0;
  r.pod(version);
  if (version < 2 || version > kVersion)
    throw std::runtime_error("world snapshot: version " + std::to_string(version) +
                             " is not supported (expected 2 to " + std::to_string(kVersion) + ")");
  Settings s;
  settings_fields(r, s);
  if (version >= 3) {
    r.pod(s.solver);
    r.pod(s.anderson_memory);
  }
  s.sweep_block_rows = 0;
  if (version >= 5) r.pod(s.sweep_block_rows);
  s.hot_row_fraction = 0.0;  // a run saved before hot rows existed goes on without them
  if (version >= 6) r.pod(s.hot_row_fraction);
  if (version >= 3) s.validate();
  int n = 0;
  r.pod(n);
  if (n < 1 || n > 4096) throw std::runtime_error("world snapshot: corrupt friction table");
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b) {
      double mu = 0.0;
      r.pod(mu);
      if (b >= a) s.friction.set(a, b, mu);
    }
  World w(s);
  r.pod(w.period_.origin);
  r.pod(w.period_.length);
  r.pod(w.period_rate_);
  body_fields(r, w.bodies_);
  contactor_fields(r, w.contactors_);
  const std::size_t nc = w.contactors_.size();
  w.contactors_.centre.assign(nc, Vec2::Zero());
  w.contactors_.axis.assign(nc, Vec2(1.0, 0.0));
  w.contactors_.lever.assign(nc, Vec2::Zero());
  contact_fields(r, w.contacts_);
  if (version >= 4)
    r.pod(w.last_);
  else
    r.prefix(w.last_, offsetof(StepReport, unbalanced_mean));
  r.pod(w.stats_);
  r.pod(w.time_);
  r.pod(w.dmin_);
  r.pod(w.has_rcr_);
  r.pod(w.force_general_);
  w.topology_changed_ = true;
  w.refresh_contactor_poses();
  return w;
}

}  // namespace granular
