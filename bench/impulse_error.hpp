// How far the impulses of one solve of a recorded problem (World::capture_solve_input) are
// from another's of the same problem: the benchmarks that solve recorded problems again
// (solver_variants --same-problems, newton_probe) compare with a tight solve so.
#pragma once

#include <cmath>
#include <cstddef>

#include "engine/world.hpp"

namespace granular::bench {

// RMS of the impulse differences over the RMS reference impulse (0 when the reference has none).
inline double impulse_error(const World::SolveInput& got, const World::SolveInput& ref) {
  double d2 = 0.0, f2 = 0.0;
  for (std::size_t k = 0; k < ref.rows.size(); ++k) {
    const double dn = got.rows[k].rn - ref.rows[k].rn, dt = got.rows[k].rt - ref.rows[k].rt;
    d2 += dn * dn + dt * dt;
    f2 += ref.rows[k].rn * ref.rows[k].rn + ref.rows[k].rt * ref.rows[k].rt;
  }
  return f2 > 0.0 ? std::sqrt(d2 / f2) : 0.0;
}

}  // namespace granular::bench
