// The world: bodies, contactors, walls and the Moreau-Jean time stepping that moves them.
//
// One step (world.cpp):
//   1. contactor poses at the mid-step configuration q_m = q + (1 - theta) dt v_start;
//   2. candidate pairs (neighbour_list.hpp), rebuilt only when no longer valid;
//   3. contact points of this step (contact_set.hpp), warm-started from the last step by key;
//   4. free velocities v_free = v + dt M^-1 (F + m g) on free axes, the imposed velocity on
//      imposed ones;
//   5. NLGS on the contact impulses (nlgs.hpp; Anderson-accelerated, nlgs_anderson.hpp, when
//      Settings::solver says so): v = v_free + M^-1 H r;
//   6. positions q = q_m + theta dt v_end, x wrapped into the period.
// Together, q_end = q + dt ((1 - theta) v_start + theta v_end): the theta-scheme. Contact
// geometry (points, gaps, branch vectors) is that of the mid-step configuration.
//
// Units are whatever the caller uses; the study protocols use grain size 1, density 1 and
// pressure 1.
#pragma once

#include <iosfwd>
#include <memory>
#include <span>
#include <vector>

#include "engine/bodies.hpp"
#include "engine/contact_set.hpp"
#include "engine/diagnostics.hpp"
#include "engine/neighbour_list.hpp"
#include "engine/nlgs.hpp"
#include "engine/nlgs_anderson.hpp"
#include "engine/nlgs_partitioned.hpp"
#include "engine/settings.hpp"

namespace granular {

// One contact as handed out for output and analysis: forces (impulse / dt), world geometry.
struct ContactRecord {
  ContactorId a, b;  // the normal points from a to b
  BodyId body_a, body_b;
  std::uint8_t feature;
  Vec2 point;
  Vec2 normal;
  double gap;
  double fn, ft;  // force on b along normal and tangent perp(normal); the opposite on a
  Vec2 branch;    // centre of b (minimum image) minus centre of a; zero for wall contacts
};

class World {
 public:
  // Throws std::invalid_argument (naming the value) if the settings are invalid.
  explicit World(const Settings& settings);

  // --- building the scene -------------------------------------------------------------------
  // A grain: disk (lambda = 1) or RCR of size d, elongation lambda, at angle (of its core axis).
  BodyId add_grain(const Vec2& position, double angle, double d, double lambda, int material = 0,
                   double density = 1.0);
  // A flat wall y = level; side +1 holds grains above it, -1 below. Its mass counts only
  // on axes left free; by default every axis is imposed at zero velocity (a fixed wall).
  BodyId add_wall(double level, int side, double mass, int material = 0);
  // Glues `grain`'s contactors onto `target` (e.g. a wall): they move as one rigid body from
  // now on; the target's centre of mass and inertia are recomputed. The grain body keeps its
  // id but carries nothing afterwards.
  void attach(BodyId grain, BodyId target);

  void set_dof(BodyId body, Axis axis, DofMode mode, double imposed_velocity = 0.0);
  void set_force(BodyId body, Axis axis, double force);
  void set_velocity(BodyId body, const Vec2& v, double angular);
  // The period length changes at `rate` (length per time) from the next step on: a contact
  // across the boundary sees the image of its far grain move at k * rate along x (k periods
  // away), so the box is strained from its periodic boundary, not by moving every grain.
  // Used to bring the horizontal stress to a target in a periodic box. 0 stops it.
  void set_period_rate(double rate);
  double period_length() const { return period_.length; }
  void set_settings(const Settings& settings);
  // Threads of the NLGS sweep (nlgs_partitioned.hpp); 1, the default, is the serial sweep.
  // The Anderson-accelerated solve is serial whatever is set here (nlgs_anderson.hpp).
  // Results are deterministic for a given count and differ between counts by the visiting
  // order, within the solver tolerance. Not part of a snapshot: a loaded world sweeps on one
  // thread until told otherwise. Throws std::invalid_argument outside 1..64.
  void set_threads(int threads);
  int threads() const { return parallel_.solver ? parallel_.solver->threads() : 1; }
  // The partition of the last step's contacts (null on one thread).
  const PartitionStats* last_partition() const {
    return parallel_.solver ? &parallel_.solver->last_partition() : nullptr;
  }
  // Benchmarks only: run the general shape dispatch even in a disks-only scene, to measure
  // what the disks-only shortcut saves.
  void force_general_shape_paths(bool on) { force_general_ = on; }
  // Benchmarks only: while set, each step copies the input of its contact solve (the bodies
  // with their free velocities and the warm start applied, and the rows) into *to, so other
  // solvers can be tried on exactly the problem a step solved. Null stops it; a copy of the
  // world does not capture. The partition's inputs come with them, so that the partitioned
  // solve (nlgs_partitioned.hpp) can be given the same problem.
  struct SolveInput {
    std::vector<SolverBody> bodies;
    std::vector<SolverRow> rows;
    std::vector<double> body_x, row_x;
    std::vector<std::uint8_t> body_kind;
    double period_origin = 0.0, period_length = 0.0;
  };
  void capture_solve_input(SolveInput* to) { capture_.to = to; }

  // --- stepping -----------------------------------------------------------------------------
  StepReport step();

  // --- reading the state --------------------------------------------------------------------
  const Settings& settings() const { return settings_; }
  const BodyTable& bodies() const { return bodies_; }
  const ContactorTable& contactors() const { return contactors_; }
  const RunStats& stats() const { return stats_; }
  const StepReport& last_report() const { return last_; }
  double time() const { return time_; }
  double dmin() const { return dmin_; }
  bool has_rcr() const { return has_rcr_; }
  std::size_t contact_count() const { return contacts_.size(); }

  // Assembled only when asked (the stepping itself never builds these).
  void contact_records(std::vector<ContactRecord>& out) const;

  // --- snapshots (world_snapshot.cpp) -------------------------------------------------------
  // The complete state, bit for bit: a world loaded from a snapshot takes exactly the steps
  // the saved one would have taken. Binary, little-endian, versioned; throws std::runtime_error
  // on a stream error or a snapshot that is not one of ours.
  void save(std::ostream& out) const;
  static World load(std::istream& in);

 private:
  BodyId add_body(const Vec2& position, double angle, double mass, double inertia);
  ContactorId add_contactor(BodyId body, ShapeKind kind, double radius, double half_length,
                            int material, int side);
  void refresh_contactor_poses();
  void build_rows();
  NlgsResult solve_partitioned();
  void fill_partition_inputs();             // body_x_, body_kind_, row_x_
  void advance_positions(double fraction);  // q += fraction dt v, x wrapped
  double kinetic_energy() const;

  Settings settings_;
  Period period_;
  BodyTable bodies_;
  ContactorTable contactors_;
  NeighbourList neighbours_;
  ContactList contacts_, previous_;
  std::vector<SolverBody> solver_bodies_;
  std::vector<SolverRow> rows_;
  // Owns the partitioned solver; a copy of the world gets a team of its own, of the same size.
  struct PartitionedSlot {
    std::unique_ptr<PartitionedNlgs> solver;
    PartitionedSlot() = default;
    PartitionedSlot(const PartitionedSlot& o) { *this = o; }
    PartitionedSlot(PartitionedSlot&&) noexcept = default;
    PartitionedSlot& operator=(PartitionedSlot&&) noexcept = default;
    PartitionedSlot& operator=(const PartitionedSlot& o) {
      if (this != &o)
        solver = o.solver ? std::make_unique<PartitionedNlgs>(o.solver->threads()) : nullptr;
      return *this;
    }
  };
  PartitionedSlot parallel_;
  std::vector<double> body_x_, row_x_;  // inputs of the partition, kept between steps
  std::vector<std::uint8_t> body_kind_;
  StepReport last_;
  RunStats stats_;
  double time_ = 0.0;
  double period_rate_ = 0.0;
  double dmin_ = 0.0;
  bool has_rcr_ = false;
  bool topology_changed_ = true;
  bool force_general_ = false;
  struct CaptureSlot {
    SolveInput* to = nullptr;
    CaptureSlot() = default;
    CaptureSlot(const CaptureSlot&) {}
    CaptureSlot& operator=(const CaptureSlot&) {
      to = nullptr;
      return *this;
    }
  };
  CaptureSlot capture_;
};

}  // namespace granular
