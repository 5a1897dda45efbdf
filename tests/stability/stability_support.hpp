// Helpers of the stability group (docs/accuracy.md, "Numerical stability envelope"): the size
// switch, the checks every case makes on the state of a world, and the envelope a case prints.
//
// Every case checks, on the state it reaches (every step in scenes stepped here, at the
// protocol's hooks in SimpleShear runs):
//  - finite: every body's position, angle, velocity and angular velocity, every contact's
//    point, normal, gap and forces, the period;
//  - admissible forces: fn >= 0 and |ft| <= mu fn, what the local Coulomb solve guarantees
//    whatever the convergence of the sweep (garbage would break it first);
//  - inside the box: every grain's surface between the two wall lines (up to the overlap
//    bound of the case) and every free body's x in [origin, origin + L);
//  - the case's bounds on the interpenetration (relative to dmin) and the kinetic energy.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "engine/world.hpp"
#include "protocol/simple_shear.hpp"

namespace granular::stability {

// GRANULAR_STABILITY_FULL=1 selects the full sizes; anything else (or unset) the reduced ones
// that CI runs.
inline bool full_size() {
  const char* v = std::getenv("GRANULAR_STABILITY_FULL");
  return v != nullptr && std::string_view(v) == "1";
}

template <class T>
T sized(T reduced, T full) {
  return full_size() ? full : reduced;
}

// World position of contactor k from its body's state at the end of the step (the table's own
// poses are those of the last mid-step detection).
inline Vec2 contactor_position(const World& w, ContactorId k) {
  const BodyTable& b = w.bodies();
  const ContactorTable& c = w.contactors();
  const BodyId body = c.body[k];
  return b.position[body] + rotate(c.offset[k], std::cos(b.angle[body]), std::sin(b.angle[body]));
}

inline double contactor_angle(const World& w, ContactorId k) {
  return w.bodies().angle[w.contactors().body[k]] + w.contactors().angle_offset[k];
}

struct WallLevels {
  bool found = false;
  double bottom = 0.0, top = 0.0;
};

// The wall with grains above it (side +1) and the one with grains below it (side -1).
inline WallLevels wall_levels(const World& w) {
  const ContactorTable& c = w.contactors();
  WallLevels l;
  bool bottom = false, top = false;
  for (ContactorId k = 0; k < c.size(); ++k) {
    if (c.kind[k] != ShapeKind::Wall) continue;
    const double y = contactor_position(w, k).y();
    if (c.wall_side[k] > 0) l.bottom = bottom ? std::max(l.bottom, y) : y, bottom = true;
    if (c.wall_side[k] < 0) l.top = top ? std::min(l.top, y) : y, top = true;
  }
  l.found = bottom && top;
  return l;
}

inline bool finite(const Vec2& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y());
}

// No NaN or infinity in the bodies, the contacts and the period.
inline ::testing::AssertionResult state_is_finite(const World& w) {
  const BodyTable& b = w.bodies();
  for (BodyId i = 0; i < b.size(); ++i) {
    if (!finite(b.position[i]) || !std::isfinite(b.angle[i]) || !finite(b.velocity[i]) ||
        !std::isfinite(b.angular_velocity[i]))
      return ::testing::AssertionFailure()
             << "body " << i << " is not finite: position (" << b.position[i].transpose()
             << "), angle " << b.angle[i] << ", velocity (" << b.velocity[i].transpose()
             << "), spin " << b.angular_velocity[i];
  }
  if (!std::isfinite(w.period_length()))
    return ::testing::AssertionFailure() << "period " << w.period_length();
  std::vector<ContactRecord> rec;
  w.contact_records(rec);
  for (const ContactRecord& r : rec) {
    if (!finite(r.point) || !finite(r.normal) || !std::isfinite(r.gap) || !std::isfinite(r.fn) ||
        !std::isfinite(r.ft) || !finite(r.branch))
      return ::testing::AssertionFailure()
             << "contact " << r.a << "-" << r.b << " (feature " << int(r.feature)
             << ") is not finite: point (" << r.point.transpose() << "), normal ("
             << r.normal.transpose() << "), gap " << r.gap << ", fn " << r.fn << ", ft " << r.ft;
    if (std::abs(r.normal.norm() - 1.0) > 1e-12)
      return ::testing::AssertionFailure() << "contact " << r.a << "-" << r.b
                                           << ": normal not unit (" << r.normal.transpose() << ")";
  }
  return ::testing::AssertionSuccess();
}

// fn >= 0 and |ft| <= mu fn at every contact. The local solver returns either a point inside
// the cone or one on its edge computed as rt = +-mu rn, so the only slack is the rounding of
// that product (1e-12 relative, with an absolute floor for fn ~ 0).
inline ::testing::AssertionResult forces_admissible(const World& w) {
  std::vector<ContactRecord> rec;
  w.contact_records(rec);
  const ContactorTable& c = w.contactors();
  for (const ContactRecord& r : rec) {
    const double mu = w.settings().friction.get(c.material[r.a], c.material[r.b]);
    if (r.fn < 0.0 || std::abs(r.ft) > mu * r.fn * (1.0 + 1e-12) + 1e-300)
      return ::testing::AssertionFailure() << "contact " << r.a << "-" << r.b << ": fn " << r.fn
                                           << ", ft " << r.ft << " outside the cone mu " << mu;
  }
  return ::testing::AssertionSuccess();
}

// Every grain's surface between the wall lines, up to `slack` (an absolute length: the overlap
// a grain may have with a wall), and every free body's x inside the period.
inline ::testing::AssertionResult grains_inside(const World& w, double slack) {
  const ContactorTable& c = w.contactors();
  const BodyTable& b = w.bodies();
  const WallLevels walls = wall_levels(w);
  const double L = w.period_length(), x0 = w.settings().period_origin;
  for (BodyId i = 0; i < b.size(); ++i) {
    if (b.absorbed[i] || L <= 0.0) continue;
    const double x = b.position[i].x();
    if (!(x >= x0 && x < x0 + L))
      return ::testing::AssertionFailure()
             << "body " << i << " at x " << x << " outside the period [" << x0 << ", " << x0 + L
             << ")";
  }
  if (!walls.found) return ::testing::AssertionSuccess();
  if (!(walls.top > walls.bottom))
    return ::testing::AssertionFailure()
           << "top wall " << walls.top << " not above the bottom wall " << walls.bottom;
  for (ContactorId k = 0; k < c.size(); ++k) {
    if (c.kind[k] == ShapeKind::Wall) continue;
    const Vec2 p = contactor_position(w, k);
    const double reach = c.radius[k] + c.half_length[k] * std::abs(std::sin(contactor_angle(w, k)));
    if (p.y() - reach < walls.bottom - slack || p.y() + reach > walls.top + slack)
      return ::testing::AssertionFailure()
             << "grain contactor " << k << " at (" << p.transpose() << "), extent " << reach
             << ", outside the walls [" << walls.bottom << ", " << walls.top << "] (slack " << slack
             << ")";
  }
  return ::testing::AssertionSuccess();
}

// The bounds of one case.
struct Bounds {
  double penetration = 0.05;  // max overlap / dmin
  double kinetic = 0.0;       // max kinetic energy of the grains
};

// What a case measured: the worst interpenetration and kinetic energy seen, the steps whose
// NLGS hit its cap, the wall time. Printed as one "[envelope]" line for docs/accuracy.md.
struct Envelope {
  std::string name;
  double max_penetration = 0.0;  // relative to dmin
  double max_kinetic = 0.0;
  std::int64_t observed = 0;                // reports seen
  std::int64_t observed_not_converged = 0;  // of those, hit the cap
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();

  explicit Envelope(std::string n) : name(std::move(n)) {}
  void observe(const StepReport& r) {
    max_penetration = std::max(max_penetration, r.max_penetration);
    max_kinetic = std::max(max_kinetic, r.kinetic_energy);
    ++observed;
    if (!r.converged) ++observed_not_converged;
  }
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  void print(const World& w, const std::string& settings, const Bounds& bounds) const {
    std::printf(
        "[envelope] %s | %s | %s | max pen/dmin %.3g (bound %.3g) | max KE %.3g (bound %.3g) | "
        "not converged %lld / %lld steps | %.1f s\n",
        name.c_str(), full_size() ? "full" : "reduced", settings.c_str(), max_penetration,
        bounds.penetration, max_kinetic, bounds.kinetic,
        static_cast<long long>(w.stats().steps_not_converged),
        static_cast<long long>(w.stats().steps), seconds());
  }
};

// The checks of one state against the bounds of its case.
inline ::testing::AssertionResult state_ok(const World& w, const Bounds& bounds) {
  if (auto r = state_is_finite(w); !r) return r;
  if (auto r = forces_admissible(w); !r) return r;
  if (auto r = grains_inside(w, bounds.penetration * w.dmin()); !r) return r;
  const StepReport& last = w.last_report();
  if (!(last.max_penetration <= bounds.penetration))
    return ::testing::AssertionFailure()
           << "step " << last.step << ": interpenetration " << last.max_penetration
           << " dmin above the bound " << bounds.penetration;
  if (!(last.kinetic_energy <= bounds.kinetic))
    return ::testing::AssertionFailure() << "step " << last.step << ": kinetic energy "
                                         << last.kinetic_energy << " above " << bounds.kinetic;
  return ::testing::AssertionSuccess();
}

// Steps a world, observing every report and checking the state after every step; stops at the
// first failed check (reported once, with the step).
inline ::testing::AssertionResult run_checked(World& w, std::int64_t steps, const Bounds& bounds,
                                              Envelope& env) {
  for (std::int64_t s = 0; s < steps; ++s) {
    env.observe(w.step());
    if (auto r = state_ok(w, bounds); !r) return r;
  }
  return ::testing::AssertionSuccess();
}

// Total mass of the free (not wall, not glued) bodies.
inline double grain_mass(const World& w) {
  const BodyTable& b = w.bodies();
  double m = 0.0;
  for (BodyId i = 0; i < b.size(); ++i)
    if (!b.absorbed[i] && !b.has_wall[i]) m += b.mass[i];
  return m;
}

// A SimpleShear run watched through its observers: compression every 20 steps (the protocol's
// sampling), shear every step. The first failed check stops the run and is kept.
//
// Kinetic energy bound of a protocol run. Contacts are perfectly inelastic and never push an
// existing overlap out (docs/engine.md), so the grains gain kinetic energy only from the work
// of the loads: during compression the pressure on the top wall and the barostat on the period
// do at most P V0 (V0 the box area after deposition: the box cannot shrink below nothing);
// during shear the moving wall's work is dissipated, and the grains of a shear flow cannot move
// faster than the wall on average, so their energy stays below M v_w^2 / 2 (a linear profile
// holds M v_w^2 / 6). The compression's ceiling is P V0; the shear has its own, E0 + M v_w^2 / 2
// with E0 the energy left at its start: the compression's P V0 (about 200 for 150 grains) would
// let a shear whose energy is about 0.5 blow up a hundredfold unseen. Unstable schemes exceed
// either by orders of magnitude.
//
// The shear's strain is also measured: the top wall's travel in x (unwrapped across the period)
// over the height at the start, checked against the target by the cases.
struct ShearWatch {
  SimpleShear& run;
  Bounds bounds;
  Envelope env;
  ::testing::AssertionResult failure = ::testing::AssertionSuccess();
  std::int64_t shear_not_converged = 0;  // shear-phase reports with converged = false
  std::int64_t shear_steps = 0;
  double compression_kinetic_bound = 0.0;  // P V0
  double shear_kinetic_bound = 0.0;        // E0 + M v_w^2 / 2
  double shear_max_kinetic = 0.0;
  double flow_energy = 0.0;  // M v_w^2 / 6, the energy of a linear velocity profile
  double h0 = 0.0;           // wall gap at the start of the shear
  double wall_travel = 0.0;  // the top wall's x displacement over the shear

  ShearWatch(SimpleShear& r, std::string name, double penetration) : run(r), env(std::move(name)) {
    const World& w = run.world();
    const WallLevels l = wall_levels(w);
    const double v0 = w.period_length() * (l.top - l.bottom);
    bounds.penetration = penetration;
    bounds.kinetic = r.params().pressure * v0;  // replaced by the shear's own in shear()
    compression_kinetic_bound = bounds.kinetic;
  }

  bool check() {
    const World& w = run.world();
    env.observe(w.last_report());
    if (failure) failure = state_ok(w, bounds);
    return static_cast<bool>(failure);  // true: all well so far
  }

  CompressionReport compress(std::int64_t max_steps) {
    CompressionObserver obs;
    obs.should_stop = [this] { return !check(); };
    return run.compress(max_steps, obs);
  }

  double top_wall_x() const {
    const BodyTable& b = run.world().bodies();
    return b.position[static_cast<BodyId>(b.size() - 1)].x();
  }

  bool shear() {
    const World& w = run.world();
    double x = top_wall_x();
    // The first call of should_stop comes before the first step: the velocity is imposed then.
    const double e0 = w.last_report().kinetic_energy;
    ShearObserver obs;
    const auto follow = [this, &x] {
      const double L = run.world().period_length();
      const double now = top_wall_x();
      wall_travel += now - x + L * std::nearbyint((x - now) / L);
      x = now;
      shear_max_kinetic = std::max(shear_max_kinetic, run.world().last_report().kinetic_energy);
    };
    obs.should_stop = [this, &follow, e0] {
      if (shear_kinetic_bound == 0.0) {  // the shear has started: walls glued, velocity imposed
        const WallLevels l = wall_levels(run.world());
        h0 = l.top - l.bottom;
        const double vw = run.wall_velocity();
        flow_energy = grain_mass(run.world()) * vw * vw / 6.0;
        shear_kinetic_bound = e0 + 3.0 * flow_energy;
        bounds.kinetic = shear_kinetic_bound;
      }
      if (run.world().stats().steps == 0 || run.strain() == 0.0) return !check();
      ++shear_steps;
      if (!run.world().last_report().converged) ++shear_not_converged;
      follow();
      return !check();
    };
    const bool done = run.shear(obs);
    // The last step is not followed by a should_stop call.
    ++shear_steps;
    if (!run.world().last_report().converged) ++shear_not_converged;
    follow();
    env.observe(run.world().last_report());
    if (failure) failure = state_ok(run.world(), bounds);
    return done;
  }
};

}  // namespace granular::stability
