#include "engine/world.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace granular {

namespace {

[[noreturn]] void refuse(const std::string& what, double value, const std::string& rule) {
  std::ostringstream msg;
  msg.precision(17);
  msg << what << " " << rule << " (got " << value << ")";
  throw std::invalid_argument(msg.str());
}

using Clock = std::chrono::steady_clock;

double seconds_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

bool is_power_of_ten(std::int64_t n) {
  while (n >= 10 && n % 10 == 0)
    n /= 10;
  return n == 1;
}

}  // namespace

World::World(const Settings& settings) {
  set_settings(settings);
}

void World::set_settings(const Settings& settings) {
  settings.validate();
  settings_ = settings;
  period_ = Period{settings.period_origin, settings.period_length};
  topology_changed_ = true;  // alert distance or skin may have changed: rebuild the candidates
}

void World::set_period_rate(double rate) {
  if (!period_.active()) refuse("period rate", rate, "needs a periodic world");
  if (!std::isfinite(rate)) refuse("period rate", rate, "must be finite");
  period_rate_ = rate;
}

BodyId World::add_body(const Vec2& position, double angle, double mass, double inertia) {
  if (!std::isfinite(position.x())) refuse("body position x", position.x(), "must be finite");
  if (!std::isfinite(position.y())) refuse("body position y", position.y(), "must be finite");
  if (!std::isfinite(angle)) refuse("body angle", angle, "must be finite");
  const BodyId id = static_cast<BodyId>(bodies_.size());
  bodies_.position.push_back(position);
  bodies_.angle.push_back(angle);
  bodies_.velocity.push_back(Vec2::Zero());
  bodies_.angular_velocity.push_back(0.0);
  bodies_.mass.push_back(mass);
  bodies_.inertia.push_back(inertia);
  bodies_.mode.push_back({DofMode::Free, DofMode::Free, DofMode::Free});
  bodies_.imposed.push_back({0.0, 0.0, 0.0});
  bodies_.force.push_back({0.0, 0.0, 0.0});
  bodies_.has_wall.push_back(0);
  bodies_.absorbed.push_back(0);
  topology_changed_ = true;
  return id;
}

ContactorId World::add_contactor(BodyId body, ShapeKind kind, double radius, double half_length,
                                 int material, int side) {
  if (material < 0) refuse("contactor material", material, "must be >= 0");
  const ContactorId id = static_cast<ContactorId>(contactors_.size());
  contactors_.kind.push_back(kind);
  contactors_.radius.push_back(radius);
  contactors_.half_length.push_back(half_length);
  contactors_.offset.push_back(Vec2::Zero());
  contactors_.angle_offset.push_back(0.0);
  contactors_.material.push_back(material);
  contactors_.wall_side.push_back(side);
  contactors_.body.push_back(body);
  contactors_.origin.push_back(body);
  contactors_.centre.push_back(bodies_.position[body]);
  contactors_.axis.push_back(Vec2(1.0, 0.0));
  contactors_.lever.push_back(Vec2::Zero());
  return id;
}

BodyId World::add_grain(const Vec2& position, double angle, double d, double lambda, int material,
                        double density) {
  const MassProperties mp = rcr_mass_properties(d, lambda, density);
  const BodyId b = add_body(position, angle, mp.mass, mp.inertia);
  const bool disk = lambda == 1.0;
  add_contactor(b, disk ? ShapeKind::Disk : ShapeKind::Rcr, 0.5 * d, 0.5 * (lambda - 1.0) * d,
                material, 0);
  has_rcr_ = has_rcr_ || !disk;
  dmin_ = dmin_ == 0.0 ? d : std::min(dmin_, d);
  return b;
}

BodyId World::add_wall(double level, int side, double mass, int material) {
  if (side != 1 && side != -1)
    refuse("wall side", side, "must be +1 (grains above) or -1 (grains below)");
  if (!(mass > 0.0) || !std::isfinite(mass)) refuse("wall mass", mass, "must be finite and > 0");
  const BodyId b = add_body(Vec2(period_.active() ? period_.origin : 0.0, level), 0.0, mass, mass);
  add_contactor(b, ShapeKind::Wall, 0.0, 0.0, material, side);
  bodies_.has_wall[b] = 1;
  bodies_.mode[b] = {DofMode::Imposed, DofMode::Imposed, DofMode::Imposed};
  return b;
}

void World::attach(BodyId grain, BodyId target) {
  if (grain >= bodies_.size()) refuse("attach: grain body id", grain, "does not exist");
  if (target >= bodies_.size()) refuse("attach: target body id", target, "does not exist");
  if (grain == target) refuse("attach: grain body id", grain, "cannot be attached to itself");
  if (bodies_.absorbed[grain]) refuse("attach: grain body id", grain, "is already attached");
  if (bodies_.absorbed[target]) refuse("attach: target body id", target, "is attached elsewhere");
  if (bodies_.has_wall[grain])
    refuse("attach: grain body id", grain, "carries a wall; attach grains onto the wall instead");

  const Vec2 pt = bodies_.position[target];
  const Vec2 pg = bodies_.position[grain];
  const Vec2 rel(period_.min_image(pg.x() - pt.x()), pg.y() - pt.y());
  const double mt = bodies_.mass[target], mg = bodies_.mass[grain];
  const double m = mt + mg;
  const Vec2 shift = rel * (mg / m);  // new centre of mass relative to the old target centre
  const double inertia = bodies_.inertia[target] + mt * shift.squaredNorm() +
                         bodies_.inertia[grain] + mg * (rel - shift).squaredNorm();

  const double at = bodies_.angle[target], ag = bodies_.angle[grain];
  const double ct = std::cos(at), st = std::sin(at), cg = std::cos(ag), sg = std::sin(ag);
  for (ContactorId k = 0; k < contactors_.size(); ++k) {
    if (contactors_.body[k] == target) {
      const Vec2 world = rotate(contactors_.offset[k], ct, st) - shift;
      contactors_.offset[k] = rotate(world, ct, -st);
    } else if (contactors_.body[k] == grain) {
      const Vec2 world = rel + rotate(contactors_.offset[k], cg, sg) - shift;
      contactors_.offset[k] = rotate(world, ct, -st);
      contactors_.angle_offset[k] += ag - at;
      contactors_.body[k] = target;
    }
  }
  bodies_.position[target] = Vec2(period_.wrap(pt.x() + shift.x()), pt.y() + shift.y());
  bodies_.mass[target] = m;
  bodies_.inertia[target] = inertia;
  bodies_.has_wall[target] = bodies_.has_wall[target] || bodies_.has_wall[grain];

  bodies_.absorbed[grain] = 1;
  bodies_.mass[grain] = 0.0;
  bodies_.inertia[grain] = 0.0;
  bodies_.velocity[grain] = Vec2::Zero();
  bodies_.angular_velocity[grain] = 0.0;
  bodies_.mode[grain] = {DofMode::Imposed, DofMode::Imposed, DofMode::Imposed};
  bodies_.imposed[grain] = {0.0, 0.0, 0.0};
  bodies_.force[grain] = {0.0, 0.0, 0.0};
  topology_changed_ = true;
}

void World::set_dof(BodyId body, Axis axis, DofMode mode, double imposed_velocity) {
  if (body >= bodies_.size()) refuse("set_dof: body id", body, "does not exist");
  if (axis < kX || axis > kRot)
    refuse("set_dof: axis", axis, "must be 0 (x), 1 (y) or 2 (rotation)");
  if (!std::isfinite(imposed_velocity))
    refuse("set_dof: imposed velocity", imposed_velocity, "must be finite");
  if (mode == DofMode::Free) {
    if (bodies_.absorbed[body])
      refuse("set_dof: body id", body, "is attached to another body and has no degrees of freedom");
    if (axis == kRot && bodies_.has_wall[body])
      refuse("set_dof: body id", body, "carries a wall, and walls cannot rotate");
  }
  const bool was_movable = bodies_.movable(body);
  bodies_.mode[body][axis] = mode;
  bodies_.imposed[body][axis] = mode == DofMode::Imposed ? imposed_velocity : 0.0;
  if (mode == DofMode::Imposed) {
    if (axis == kRot)
      bodies_.angular_velocity[body] = imposed_velocity;
    else
      bodies_.velocity[body][axis] = imposed_velocity;
  }
  if (was_movable != bodies_.movable(body)) topology_changed_ = true;
}

void World::set_force(BodyId body, Axis axis, double force) {
  if (body >= bodies_.size()) refuse("set_force: body id", body, "does not exist");
  if (axis < kX || axis > kRot)
    refuse("set_force: axis", axis, "must be 0 (x), 1 (y) or 2 (rotation)");
  if (!std::isfinite(force)) refuse("set_force: force", force, "must be finite");
  bodies_.force[body][axis] = force;
}

void World::set_velocity(BodyId body, const Vec2& v, double angular) {
  if (body >= bodies_.size()) refuse("set_velocity: body id", body, "does not exist");
  if (!std::isfinite(v.x())) refuse("set_velocity: velocity x", v.x(), "must be finite");
  if (!std::isfinite(v.y())) refuse("set_velocity: velocity y", v.y(), "must be finite");
  if (!std::isfinite(angular)) refuse("set_velocity: angular velocity", angular, "must be finite");
  auto& m = bodies_.mode[body];
  for (int a = 0; a < 2; ++a)
    bodies_.velocity[body][a] = m[a] == DofMode::Imposed ? bodies_.imposed[body][a] : v[a];
  bodies_.angular_velocity[body] =
      m[kRot] == DofMode::Imposed ? bodies_.imposed[body][kRot] : angular;
}

void World::refresh_contactor_poses() {
  ContactorTable& c = contactors_;
  for (ContactorId k = 0; k < c.size(); ++k) {
    const BodyId b = c.body[k];
    const double angle = bodies_.angle[b];
    Vec2 lever = c.offset[k];
    if (lever.x() != 0.0 || lever.y() != 0.0)
      lever = rotate(lever, std::cos(angle), std::sin(angle));
    const Vec2 p = bodies_.position[b] + lever;
    c.lever[k] = lever;
    c.centre[k] = Vec2(period_.wrap(p.x()), p.y());
    c.axis[k] = c.kind[k] == ShapeKind::Rcr ? direction(angle + c.angle_offset[k]) : Vec2(1.0, 0.0);
  }
}

void World::build_rows() {
  const double dt = settings_.time_step, theta = settings_.theta;
  const ContactorTable& c = contactors_;
  rows_.resize(contacts_.size());
  for (std::size_t k = 0; k < contacts_.size(); ++k) {
    const ContactorId ca = contacts_.a[k], cb = contacts_.b[k];
    SolverRow& r = rows_[k];
    r.ba = c.body[ca];
    r.bb = c.body[cb];
    const Vec2 n = contacts_.normal[k], t = perp(n);
    const Vec2& x = contacts_.point[k];
    // Arms from each body's centre of mass: through the contactor's lever, so they stay short
    // and exact across the period; a wall (which cannot rotate) takes the minimum image.
    const Vec2 pa = x - c.centre[ca] + c.lever[ca];
    const Vec2 pb = c.kind[cb] == ShapeKind::Wall
                        ? Vec2(period_.min_image(x.x() - bodies_.position[r.bb].x()),
                               x.y() - bodies_.position[r.bb].y())
                        : Vec2(x - c.centre[cb] - contacts_.branch_shift[k] + c.lever[cb]);
    r.nx = n.x();
    r.ny = n.y();
    r.an = cross(pa, n);
    r.at = cross(pa, t);
    r.bn = cross(pb, n);
    r.bt = cross(pb, t);
    assemble_delassus(solver_bodies_, r);
    r.mu = settings_.friction.get(c.material[ca], c.material[cb]);
    // The gap is measured at the mid-step configuration; what is left of it may close during
    // the rest of the step (nlgs.hpp).
    const double g = contacts_.gap[k];
    r.bias = g > 0.0 ? g / (theta * dt) : 0.0;
    r.bias_t = 0.0;
    if (period_rate_ != 0.0 && contacts_.branch_shift[k].x() != 0.0) {
      // b is seen through k periods; its image moves at k dL/dt along x.
      const double v_image =
          std::nearbyint(contacts_.branch_shift[k].x() / period_.length) * period_rate_;
      r.bias += v_image * n.x();
      r.bias_t = v_image * t.x();
    }
    r.rn = settings_.warm_start_scale * contacts_.rn[k];
    r.rt = settings_.warm_start_scale * contacts_.rt[k];
  }
}

void World::set_threads(int threads) {
  if (threads < 1 || threads > 64) refuse("threads", threads, "must be in 1..64");
  if (threads == this->threads()) return;
  if (threads == 1)
    parallel_.solver.reset();
  else
    parallel_.solver = std::make_unique<PartitionedNlgs>(threads);
}

void World::fill_partition_inputs() {
  const std::size_t nb = bodies_.size(), nc = contacts_.size();
  body_x_.resize(nb);
  body_kind_.resize(nb);
  for (BodyId b = 0; b < nb; ++b) {
    body_x_[b] = bodies_.position[b].x();
    // A wall spans the box, and so does whatever is glued to it.
    body_kind_[b] = bodies_.has_wall[b] ? kBodySpread : 0;
  }
  row_x_.resize(nc);
  for (std::size_t k = 0; k < nc; ++k)
    row_x_[k] = contacts_.point[k].x();
}

NlgsResult World::solve_partitioned() {
  fill_partition_inputs();
  return parallel_.solver->solve(solver_bodies_, rows_, body_x_, body_kind_, row_x_,
                                 settings_.period_origin, period_.length, settings_);
}

void World::advance_positions(double fraction) {
  const double h = fraction * settings_.time_step;
  if (h == 0.0) return;
  for (BodyId b = 0; b < bodies_.size(); ++b) {
    if (bodies_.absorbed[b]) continue;
    Vec2& p = bodies_.position[b];
    p += h * bodies_.velocity[b];
    const double unwrapped = p.x();
    p.x() = period_.wrap(unwrapped);
    // While the period changes, the image of a body k periods away moves at its velocity plus
    // k dL/dt (set_period_rate). A body wrapped by k periods becomes that image, so it takes
    // the image's velocity (as in Lees-Edwards boundary conditions); otherwise its velocity
    // would jump by dL/dt relative to its new neighbours, and a body wrapped at mid-step and
    // back at the end of the step (two different lengths) would stay stuck on the seam while
    // its velocity said it moved (found by tests/stability: overlaps growing to 0.1 dmin in
    // the barostat compression). Walls and imposed axes keep their imposed velocity.
    if (period_rate_ != 0.0 && p.x() != unwrapped && !bodies_.has_wall[b] &&
        bodies_.mode[b][kX] == DofMode::Free)
      bodies_.velocity[b].x() +=
          std::nearbyint((p.x() - unwrapped) / period_.length) * period_rate_;
    bodies_.angle[b] += h * bodies_.angular_velocity[b];
  }
}

double World::kinetic_energy() const {
  double e = 0.0;
  for (BodyId b = 0; b < bodies_.size(); ++b) {
    if (bodies_.absorbed[b] || bodies_.has_wall[b]) continue;
    e += 0.5 * (bodies_.mass[b] * bodies_.velocity[b].squaredNorm() +
                bodies_.inertia[b] * bodies_.angular_velocity[b] * bodies_.angular_velocity[b]);
  }
  return e;
}

StepReport World::step() {
  const double dt = settings_.time_step;
  StepReport rep;
  rep.step = stats_.steps + 1;
  const Clock::time_point t_start = Clock::now();

  // 1-3: the mid-step configuration q + (1 - theta) dt v, where contacts are detected (as in
  // LMGC90): with the rest of the step taken at the end velocity, every impulse then acts at
  // the configuration it is computed at, and linear and angular momentum are conserved.
  const double period_start = period_.length;
  if (period_rate_ != 0.0) {
    // Checked at the end of the step, before anything moves: the mid-step length lies between
    // the two, and a length reaching 0 only at the end would leave the world silently
    // non-periodic (length 0) with the step taken.
    const double period_end = period_start + dt * period_rate_;
    if (!(period_end > 0.0))
      refuse("period length", period_end, "must stay > 0 under the period rate");
    period_.length = period_start + (1.0 - settings_.theta) * dt * period_rate_;
  }
  advance_positions(1.0 - settings_.theta);
  refresh_contactor_poses();
  rep.neighbour_rebuild =
      neighbours_.update(contactors_, bodies_, period_, settings_.alert_distance,
                         settings_.neighbour_skin, topology_changed_);
  topology_changed_ = false;
  std::swap(previous_, contacts_);
  detect_contacts(contactors_, neighbours_.pairs(), period_, settings_.alert_distance,
                  has_rcr_ || force_general_, contacts_);
  warm_start(previous_, contacts_);
  const Clock::time_point t_detected = Clock::now();

  // 4: free velocities.
  const std::size_t nb = bodies_.size();
  solver_bodies_.resize(nb);
  for (BodyId b = 0; b < nb; ++b) {
    const auto& mode = bodies_.mode[b];
    const auto& imposed = bodies_.imposed[b];
    const auto& force = bodies_.force[b];
    const double m = bodies_.mass[b], inertia = bodies_.inertia[b];
    SolverBody& s = solver_bodies_[b];
    const bool fx = mode[kX] == DofMode::Free, fy = mode[kY] == DofMode::Free,
               fr = mode[kRot] == DofMode::Free;
    s.imx = fx ? 1.0 / m : 0.0;
    s.imy = fy ? 1.0 / m : 0.0;
    s.ii = fr ? 1.0 / inertia : 0.0;
    s.vx =
        fx ? bodies_.velocity[b].x() + dt * (force[kX] / m + settings_.gravity.x()) : imposed[kX];
    s.vy =
        fy ? bodies_.velocity[b].y() + dt * (force[kY] / m + settings_.gravity.y()) : imposed[kY];
    s.w = fr ? bodies_.angular_velocity[b] + dt * force[kRot] / inertia : imposed[kRot];
  }

  // 5: contact impulses.
  build_rows();
  apply_impulses(solver_bodies_, rows_);
  if (capture_.to) {
    capture_.to->bodies = solver_bodies_;
    capture_.to->rows = rows_;
    fill_partition_inputs();
    capture_.to->body_x = body_x_;
    capture_.to->body_kind = body_kind_;
    capture_.to->row_x = row_x_;
    capture_.to->period_origin = settings_.period_origin;
    capture_.to->period_length = period_.length;
  }
  const NlgsResult nl = parallel_.solver ? solve_partitioned()
                        : settings_.solver == ContactSolver::Anderson
                            ? solve_nlgs_anderson(solver_bodies_, rows_, settings_)
                            : solve_nlgs(solver_bodies_, rows_, settings_);
  const Clock::time_point t_solved = Clock::now();
  // The unbalanced force of each grain, m |v_end - v_start| / dt: the net force of its contacts
  // and the external forces over the step (one pass over the bodies, as the copy-back).
  double unbalanced_sum = 0.0, unbalanced_max = 0.0;
  int grains = 0;
  for (BodyId b = 0; b < nb; ++b) {
    const Vec2 v(solver_bodies_[b].vx, solver_bodies_[b].vy);
    if (!bodies_.has_wall[b] && !bodies_.absorbed[b] && bodies_.mode[b][kX] == DofMode::Free &&
        bodies_.mode[b][kY] == DofMode::Free) {
      const double f = bodies_.mass[b] * (v - bodies_.velocity[b]).norm();
      unbalanced_sum += f;
      unbalanced_max = std::max(unbalanced_max, f);
      ++grains;
    }
    bodies_.velocity[b] = v;
    bodies_.angular_velocity[b] = solver_bodies_[b].w;
  }
  int active = 0;
  double max_pen = 0.0, sum_pen = 0.0, sum_rn = 0.0;
  int overlapping = 0;
  for (std::size_t k = 0; k < contacts_.size(); ++k) {
    contacts_.rn[k] = rows_[k].rn;
    contacts_.rt[k] = rows_[k].rt;
    if (rows_[k].rn > 0.0) ++active, sum_rn += rows_[k].rn;
    const double g = contacts_.gap[k];
    if (g < 0.0) {
      ++overlapping;
      sum_pen -= g;
      max_pen = std::max(max_pen, -g);
    }
  }

  // 6: positions, the rest of the step at the end velocity.
  if (period_rate_ != 0.0) {
    period_.length = period_start + dt * period_rate_;
    settings_.period_length = period_.length;
  }
  advance_positions(settings_.theta);
  time_ += dt;

  rep.time = time_;
  rep.iterations = nl.iterations;
  rep.converged = nl.converged;
  rep.residual = nl.residual;
  rep.quad_dv = nl.quad_dv;
  rep.quad_dvr = nl.quad_dvr;
  rep.mean_dvor = nl.mean_dvor;
  rep.contacts = static_cast<int>(contacts_.size());
  rep.active_contacts = active;
  const double dref = dmin_ > 0.0 ? dmin_ : 1.0;
  rep.max_penetration = max_pen / dref;
  rep.mean_penetration = overlapping > 0 ? sum_pen / overlapping / dref : 0.0;
  rep.kinetic_energy = kinetic_energy();
  // Both per grain impulses over the mean normal impulse of the contacts that carry one: the
  // dt cancels, and the ratio is the unbalanced force relative to the mean contact force.
  if (grains > 0 && sum_rn > 0.0) {
    const double mean_rn = sum_rn / active;
    rep.unbalanced_mean = unbalanced_sum / grains / mean_rn;
    rep.unbalanced_max = unbalanced_max / mean_rn;
  }
  rep.seconds_detection = seconds_between(t_start, t_detected);
  rep.seconds_solve = seconds_between(t_detected, t_solved);
  rep.seconds_total = seconds_between(t_start, Clock::now());
  stats_.seconds_detection += rep.seconds_detection;
  stats_.seconds_solve += rep.seconds_solve;
  stats_.seconds_total += rep.seconds_total;

  ++stats_.steps;
  stats_.total_iterations += nl.iterations;
  stats_.neighbour_rebuilds = neighbours_.rebuilds();
  if (!nl.converged) {
    ++stats_.steps_not_converged;
    if (is_power_of_ten(stats_.steps_not_converged))
      spdlog::warn(
          "the contact solve ({}) hit its cap of {} sweeps at step {} (residual {:.3g}, "
          "tolerance {:.3g}); {} step(s) so far did not converge",
          to_string(settings_.solver), settings_.max_iterations, rep.step, nl.residual,
          settings_.tolerance, stats_.steps_not_converged);
  }
  if (!std::isfinite(rep.kinetic_energy) || !std::isfinite(nl.residual)) {
    std::ostringstream msg;
    msg << "step " << rep.step << " produced a non-finite state (kinetic energy "
        << rep.kinetic_energy << ", residual " << nl.residual
        << "); the time step or the scene is outside what the solver can integrate";
    throw std::runtime_error(msg.str());
  }
  last_ = rep;
  return rep;
}

void World::contact_records(std::vector<ContactRecord>& out) const {
  const double inv_dt = 1.0 / settings_.time_step;
  out.clear();
  out.reserve(contacts_.size());
  for (std::size_t k = 0; k < contacts_.size(); ++k) {
    const ContactorId a = contacts_.a[k], b = contacts_.b[k];
    ContactRecord r;
    r.a = a;
    r.b = b;
    r.body_a = contactors_.body[a];
    r.body_b = contactors_.body[b];
    r.feature = contacts_.key[k].feature;
    r.point = contacts_.point[k];
    r.normal = contacts_.normal[k];
    r.gap = contacts_.gap[k];
    r.fn = contacts_.rn[k] * inv_dt;
    r.ft = contacts_.rt[k] * inv_dt;
    r.branch =
        contactors_.kind[b] == ShapeKind::Wall
            ? Vec2::Zero()
            : Vec2(contactors_.centre[b] + contacts_.branch_shift[k] - contactors_.centre[a]);
    out.push_back(r);
  }
}

}  // namespace granular
