// The exact solution of one 2D contact: Signorini (unilateral) and Coulomb (friction) laws for
// a rigid, perfectly inelastic contact, given the contact's 2x2 Delassus block W.
//
// Unknown: the impulse r = (rn, rt). The local velocity it produces is w = wf + W r, where wf
// is the velocity the contact would have with r = 0 (plus the gap term of nlgs.hpp). Find r
// such that
//   Signorini:  wn >= 0, rn >= 0, wn rn = 0
//   Coulomb:    |rt| <= mu rn; |rt| < mu rn => wt = 0; |rt| = mu rn => rt = -mu rn sign(wt)
// In 2D the Coulomb cone has only three kinds of points, so the solution is found by trying
// them in turn: no contact (r = 0, valid when wfn >= 0), sticking (w = 0, valid inside the
// cone), and sliding in either direction (rt = s mu rn, wn = 0, valid when rn >= 0 and the
// slip opposes rt).
#pragma once

#include <cmath>
#include <initializer_list>

namespace granular {

// The Delassus block of one contact and its inverse, 32 bytes, so that a solver row holding it
// is two cache lines (nlgs.hpp). The inverse is kept as one signed reciprocal of det W, whose
// sign says how far the sticking solution W^-1 (-wf) is trusted:
//   inv_det > 0  well conditioned: the sticking solution is tried first;
//   inv_det < 0  positive definite but ill conditioned (det <= 1e-12 Wnn Wtt, e.g. two bodies
//                that share one free axis, up to round-off): a sticking "solution" there is
//                made of huge impulses along the near-null space, which change no velocity but
//                would show up as forces, so the sliding branches are tried first;
//   inv_det = 0  singular: no sticking solution.
// (A stored inverse, three entries and a flag, made the rows 152 bytes; per row pass at 10 000
// grains the 128-byte rows cost 9-17 % less on two threads, within the noise on one:
// docs/performance.md, "Engine".)
struct Delassus {
  double nn, nt, tt;  // W
  double inv_det;     // +-1 / det W, or 0 (above)

  bool trusts_sticking() const { return inv_det > 0.0; }
  // The sticking impulse s = -W^-1 wf, from the cofactors of W.
  void sticking(double wfn, double wft, double& sn, double& st) const {
    const double d = std::abs(inv_det);
    sn = (nt * wft - tt * wfn) * d;
    st = (nt * wfn - nn * wft) * d;
  }
};

static_assert(sizeof(Delassus) == 32, "four doubles");

inline Delassus make_delassus(double nn, double nt, double tt) {
  Delassus w{nn, nt, tt, 0.0};
  const double det = nn * tt - nt * nt;
  // A det so small that its reciprocal overflows (entries below 1e-148) is taken as singular.
  if (det > 0.0 && std::isfinite(1.0 / det))
    w.inv_det = det > 1e-12 * nn * tt ? 1.0 / det : -1.0 / det;
  return w;
}

// Solves for (rn, rt) given the free local velocity (wfn, wft).
inline void solve_coulomb(const Delassus& w, double mu, double wfn, double wft, double& rn,
                          double& rt) {
  if (wfn >= 0.0) {  // separating or at rest: no reaction needed
    rn = 0.0;
    rt = 0.0;
    return;
  }
  if (w.trusts_sticking()) {
    double sn, st;
    w.sticking(wfn, wft, sn, st);
    if (sn >= 0.0 && std::abs(st) <= mu * sn) {
      rn = sn;
      rt = st;
      return;
    }
  }
  // Sliding: rt = s mu rn and wn = 0 give rn = -wfn / (Wnn + s mu Wnt). The slip velocity
  // wt = wft + Wnt rn + Wtt rt must oppose rt, i.e. s wt <= 0. With Wnt = 0 (the usual case)
  // exactly one sign satisfies it; s is tried first in the direction that opposes wft.
  const double s0 = wft > 0.0 ? -1.0 : 1.0;
  for (double s : {s0, -s0}) {
    const double den = w.nn + s * mu * w.nt;
    if (!(den > 0.0)) continue;
    const double n = -wfn / den;
    const double t = s * mu * n;
    const double slip = wft + w.nt * n + w.tt * t;
    if (s * slip <= 1e-14 * (std::abs(wft) + std::abs(wfn))) {
      rn = n;
      rt = t;
      return;
    }
  }
  // An ill-conditioned but positive definite block whose only solution is sticking.
  if (w.inv_det < 0.0) {
    double sn, st;
    w.sticking(wfn, wft, sn, st);
    if (sn >= 0.0 && std::abs(st) <= mu * sn) {
      rn = sn;
      rt = st;
      return;
    }
  }
  // Not reached for a positive semi-definite block with a solution; a frictionless impulse is
  // the safe answer left.
  rn = -wfn / w.nn;
  rt = 0.0;
}

}  // namespace granular
