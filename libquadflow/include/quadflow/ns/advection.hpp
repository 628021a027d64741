// Conservative advection of cell fields by divergence-free face velocities, second order in
// space and time, unsplit: the Bell-Colella-Glaz (1989) upwind scheme, as Gerris and
// Basilisk use it.
//
// For each face, the value of s at the face centre and the half time step is extrapolated
// from the upwind cell (Taylor in space and time, the time derivative from the advection
// equation itself):
//     s_f = s_up + (sign - c) g_up / 2 - dt v_up (transverse upwind difference) / (2 h),
// with c = dt u_f / h the face's Courant number (signed), g_up the limited difference of s
// across the upwind cell (monotonised central: min(2|a|, |a + b| / 2, 2|b|) with the sign of
// a and b, 0 where they differ), v_up the upwind cell's velocity across the face's direction
// (the mean of its two faces') and its transverse difference upwinded by v_up. The flux
// u_f s_f h goes through the face once (its owner's, the fine side at a resolution jump, the
// coarse face the sum of its fine faces), and
//     s^{n+1} = s^n - dt div(u_f s_f),
// which conserves the integral of s to round-off and, for a divergence-free u_f, keeps a
// constant constant. Stable for Courant numbers up to 1/2 in each direction (the step's
// limit from `max_dt`).
//
// The extrapolation reads two cells around the upwind cell, diagonals included: the fill
// holds the tree's ghosts two deep (at a resolution jump the upwind cell of a fine face may
// be a prolonged ghost: first order there, conservative still).
#pragma once

#include "quadflow/tree/tree.hpp"

#include <vector>

namespace qf {

class Advection {
public:
  /// uf: the face velocity (divergence-free, synchronised); s fields are advected in turn.
  Advection(Tree& tree, FaceVector uf);

  /// s <- s - dt div(uf s_f) on the leaves; the ghosts of s come from its own conditions.
  void advect(Scalar s, double dt);

  /// The largest dt with Courant number `courant` (<= 1/2) on every leaf face.
  double max_dt(double courant = 0.5) const;

private:
  Tree& t_;
  FaceVector uf_, flux_;
  Scalar change_;
  mutable std::vector<double> scratch_;
};

} // namespace qf
