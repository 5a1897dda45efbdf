// Everything that parameterises the time stepping and the contact solver.
#pragma once

#include <string>
#include <vector>

#include "geometry/vec2.hpp"

namespace granular {

// Which reductions the NLGS convergence check uses (see nlgs.hpp for the formulas).
enum class ConvergenceNorm : unsigned char {
  Quad,  // quadratic means over the contacts (LMGC90's "Quad")
  Maxm,  // maxima instead of means (stricter)
};

const char* to_string(ConvergenceNorm norm);

// How the contact impulses of a step are solved (both meet the same convergence check).
enum class ContactSolver : unsigned char {
  Nlgs,      // nonlinear Gauss-Seidel: symmetric sweeps until the check passes (nlgs.hpp)
  Anderson,  // the same sweeps, Anderson-accelerated (nlgs_anderson.hpp)
};

// "nlgs" or "anderson": the names study files use.
const char* to_string(ContactSolver solver);

// Coulomb friction coefficients per pair of materials (symmetric). Material ids are small
// integers given to contactors; the table grows to the largest id set.
class FrictionTable {
 public:
  FrictionTable() : FrictionTable(0.4) {}
  explicit FrictionTable(double mu_all) : n_(1), mu_{mu_all} {}

  // Sets mu for the pair (a, b) and (b, a). Throws std::invalid_argument for mu < 0 or NaN,
  // or a negative material id.
  void set(int a, int b, double mu);
  double get(int a, int b) const;
  int materials() const { return n_; }

 private:
  int n_;
  std::vector<double> mu_;  // n_ x n_, row-major
};

struct Settings {
  double time_step = 1e-3;
  // Moreau-Jean theta in [0.5, 1]: 0.5 is the mid-point rule, 1 the implicit Euler scheme.
  double theta = 0.5;

  // NLGS: convergence tolerance, sweep cap, sweeps between two convergence checks, relaxation.
  double tolerance = 1.666e-4;
  int max_iterations = 10000;
  int check_every = 10;
  double relaxation = 1.0;
  ConvergenceNorm norm = ConvergenceNorm::Quad;
  // The warm start takes this fraction of the previous step's impulses (1: all of them). Below
  // 1, force that no load needs any more (a statically indeterminate part, e.g. a grain locked
  // between two parts of one rigid body) fades instead of being carried forever.
  double warm_start_scale = 1.0;
  // The solve, and for ContactSolver::Anderson how many past iterates it mixes.
  ContactSolver solver = ContactSolver::Nlgs;
  int anderson_memory = 5;
  // The blocked schedule of the serial sweeps (nlgs.hpp): a solve on one thread with more rows
  // than this cuts them into blocks of at most this many and sweeps each block forward and
  // backward before the next. 0 sweeps every row in turn. The partitioned solve on several
  // threads does not block (nlgs_partitioned.hpp says why), nor does the accelerated solve with
  // hot rows (hot_rows.hpp).
  int sweep_block_rows = 4000;
  // The accelerated solve's hot rows (hot_rows.hpp): each map adds sweeps over the rows whose
  // impulses changed the most, this fraction of them and their neighbours (on several threads,
  // of each thread's strip: nlgs_partitioned.hpp), where those changes are concentrated. 0
  // leaves them out; NLGS does not use it. Off by default: on, three of the study's tests ended
  // otherwise (docs/performance.md, "When hot rows pay").
  double hot_row_fraction = 0.0;

  FrictionTable friction{0.4};
  Vec2 gravity{0.0, 0.0};

  // Pairs whose surfaces are closer than alert_distance get a contact, so a gap that closes
  // during a step is caught. Candidate pairs are gathered within alert_distance +
  // neighbour_skin and reused until some contactor has moved by more than neighbour_skin / 2.
  double alert_distance = 0.01;
  double neighbour_skin = 0.1;

  // Periodic boundary along x: 0 disables it.
  double period_origin = 0.0;
  double period_length = 0.0;

  // Throws std::invalid_argument with a message naming the first bad value.
  void validate() const;
};

}  // namespace granular
