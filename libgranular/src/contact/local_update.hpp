// The local update of one contact in the NLGS sweeps (contact/solver.hpp for the law), shared
// by the sequential sweeps, the warm start and the colour kernels (contact/colour_sweep.hpp),
// whose vector form computes the same operations in the same order. C is a Contact, or a
// view of one entry of ContactLanes with the same field names.
#pragma once

#include "granular/contact/colour_sweep.hpp"
#include "granular/contact/solver.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace granular::contact::detail {

/// The impulse of contact c applied to its bodies: v += M^-1 H^T dP.
template <class C> inline void apply(SolverBody& bi, SolverBody& bj, const C& c, double dpn, double dpt) {
  const double tx = -c.ny, ty = c.nx;
  const double px = dpn * c.nx + dpt * tx, py = dpn * c.ny + dpt * ty;
  bi.vx -= px * bi.inv_m;
  bi.vy -= py * bi.inv_m;
  bi.omega -= bi.r * dpt * bi.inv_I;
  if (c.is_wall()) return; // a wall's velocity is prescribed (and shared by coloured contacts)
  bj.vx += px * bj.inv_m;
  bj.vy += py * bj.inv_m;
  bj.omega -= bj.r * dpt * bj.inv_I;
}

/// One local update of contact c; returns |dP_n| + |dP_t| and adds |P| to `sum_p`. With
/// `latched`, a contact that carries an impulse stays active whatever its predicted gap.
template <class C>
inline double relax_contact(std::vector<SolverBody>& bodies, C&& c, double mu, double relax, bool latched,
                            double& sum_p) {
  SolverBody& bi = bodies[c.i];
  SolverBody& bj = bodies[c.j];
  const double tx = -c.ny, ty = c.nx;
  const double dvx = bj.vx - bi.vx, dvy = bj.vy - bi.vy;
  const double un = dvx * c.nx + dvy * c.ny;
  const double ut = dvx * tx + dvy * ty - (bi.r * bi.omega + bj.r * bj.omega);
  // local velocities without this contact's own impulse (W is diagonal for disks)
  const double bn = un - c.wn * c.pn;
  const double bt = ut - c.wt * c.pt;
  const double g_hat = c.g_rest + c.g_slope * bn;
  double pn = 0.0, pt = 0.0;
  if (g_hat <= 0.0 || (latched && c.pn > 0.0)) {
    pn = std::max(0.0, (c.target - bn) * c.wn_inv);
    const double bound = mu * pn;
    pt = std::clamp(-bt * c.wt_inv, -bound, bound); // stick trial projected on Coulomb's segment
  }
  const double dpn = relax * (pn - c.pn), dpt = relax * (pt - c.pt);
  c.pn += dpn;
  c.pt += dpt;
  apply(bi, bj, c, dpn, dpt);
  sum_p += std::abs(c.pn) + std::abs(c.pt);
  return std::abs(dpn) + std::abs(dpt);
}

/// Entry m of ContactLanes with a Contact's field names (relax_contact's C).
struct LaneView {
  std::uint32_t i, j;
  bool wall;
  const double &nx, &ny, &wn, &wt, &wn_inv, &wt_inv, &target, &g_rest, &g_slope;
  double &pn, &pt;
  bool is_wall() const { return wall; }
};
inline LaneView lane(ContactLanes& l, std::size_t m) {
  return {l.i[m],      l.j[m],      l.on_wall[m] != 0, l.nx[m],     l.ny[m],      l.wn[m], l.wt[m],
          l.wn_inv[m], l.wt_inv[m], l.target[m],       l.g_rest[m], l.g_slope[m], l.pn[m], l.pt[m]};
}

} // namespace granular::contact::detail
