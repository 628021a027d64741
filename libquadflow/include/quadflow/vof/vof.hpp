// Volume-of-fluid advection on the tree: directionally split PLIC transport of a volume
// fraction c by a face velocity field, conservative in the sense of Weymouth & Yue (J.
// Comput. Phys. 229, 2010), and the fraction's conservative inter-grid transfer.
//
// Scheme. One step of size dt is two sweeps, x then y on even steps, y then x on odd ones
// (the order alternates, so that the splitting error does not build up in one direction).
// Before each sweep the ghosts of c are filled (two layers, corners included) and every
// upwind cell is reconstructed from the current c: the mixed Youngs-centred normal of its
// 3 x 3 block and line_alpha (vof/geometry.hpp). The sweep in direction d moves, through
// each face, the fluid of the rectangle the face's normal velocity u_n sweeps in dt out of
// the upwind cell,
//     F = u_n * rectangle_fraction(upwind line, swept rectangle)     (a volume per unit
//         length and time, so that dt h F is the volume, in cells of size h),
// and updates
//     c <- c - (dt / h) (F_right - F_left) + cc (dt / h) (u_right - u_left),
// with cc = 1 where c > 1/2 at the start of the step (Weymouth & Yue's indicator, the same
// for both sweeps of the step), else 0. The last term cancels the compression or expansion
// that a split sweep sees (each sweep's 1D velocity is not divergence-free even when uf
// is): with it, c stays in [0, 1] for Courant numbers up to 1/2 per sweep, and for a
// discretely divergence-free uf the two sweeps' correction terms sum to cc div(uf) = 0,
// so the volume changes by the boundary fluxes only.
//
// Choices.
//  * Fluxes are computed once per face of the leaf tiling, by the face's owner (the fine
//    side at a resolution jump, Tree::owned_faces) at the owner's resolution: at a jump the
//    upwind cell of a fine face may be a ghost prolonged from the coarse side (by the
//    fraction's own PLIC prolongation below, so the ghost's interface is the coarse cell's
//    line). Tree::sync_faces then gives the coarse face the mean of its fine faces' F, i.e.
//    h_coarse F_coarse = sum of h_fine F_fine: the coarse cell loses what the fine cells
//    gain, and the volume is conserved across jumps to round-off. The velocity uf must be
//    synchronised the same way (Tree::sync_faces(uf)), which makes the coarse cell's
//    correction term use the mean of the fine face velocities.
//  * Full and empty upwind cells skip the reconstruction (their swept fraction is c).
//  * Bounds: values outside [0, 1] by less than 1e-12 (round-off of the flux differences)
//    are clamped, and the volume that clamping adds is reported; larger excursions are left
//    as they are (clamping them would hide a loss of conservation) and reported in
//    `worst_excess`: they mean a Courant number above 1/2 or a bug.
//  * The step reports its exact volume budget, each term summed cell by cell (Z order,
//    the same bits for any thread count):
//        change = -boundary + divergence + clamped,
//    change the sum over leaves of (c_new - c_old) h^2, boundary the net outward volume
//    through the domain's non-periodic sides (dt h F summed over both sweeps), divergence the
//    sum of cc (dt / h) (u_right - u_left) h^2 over both sweeps, i.e. cc div(uf) h^2 dt.
//    `change` and the right-hand side agree to round-off; for a divergence-free uf in a
//    closed or periodic domain both are round-off.
//  * Time step: max_dt(cfl) = cfl * min over leaf faces of h / |u_n| (cfl <= 1/2).
//
// Inter-grid. A refined cell's children take the exact areas of the parent's PLIC line
// (mixed normal from the parent's 3 x 3 ring, line_alpha of the parent's fraction) over
// each quarter of the parent: the four children average back to the parent's fraction to
// round-off, and each is in [0, 1]. Full and empty parents give full and empty children.
// Restriction is the mean, so refine-then-coarsen returns the parent to round-off. The pair
// is named "vof"; intergrid_by_name does not know it (a snapshot reader must set it back
// with Tree::set_intergrid).
#pragma once

#include "quadflow/field/intergrid.hpp"
#include "quadflow/tree/tree.hpp"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace qf::vof {

/// The child (quadrant sx, sy in {-1, +1}) of the parent cell at c by the parent's PLIC
/// line (c[i + j * stride] the parent's 3 x 3 ring, i, j in -1..1).
double prolong_fraction(const double* c, std::ptrdiff_t stride, int sx, int sy);

/// Mean restriction and PLIC prolongation: the InterGrid of a volume fraction.
InterGrid intergrid_fraction();

/// The volume budget of a step (or of all steps so far), volumes in domain units.
struct VolumeBudget {
  double change = 0.0;       ///< sum over leaves of (c_new - c_old) h^2
  double boundary = 0.0;     ///< net volume out through the non-periodic domain sides
  double divergence = 0.0;   ///< the Weymouth-Yue correction: sum of cc div(uf) h^2 dt
  double clamped = 0.0;      ///< volume added by clamping round-off excursions out of [0, 1]
  double worst_excess = 0.0; ///< largest excursion out of [0, 1] (before clamping)
  /// change - (-boundary + divergence + clamped): round-off
  double residual() const { return change - (-boundary + divergence + clamped); }
  void add(const VolumeBudget& o);
};

/// Split PLIC advection of the fraction c by the face velocity uf (normal velocity on
/// every leaf face, synchronised). c should carry intergrid_fraction() (the constructor
/// sets it) and its boundary conditions (the tree's, Neumann by default).
class PlicAdvection {
public:
  PlicAdvection(Tree& tree, Scalar c, FaceVector uf);

  /// One split step of size dt: returns its volume budget (also added to total()).
  VolumeBudget step(double dt);

  /// The largest dt with max |u_n| dt / h <= cfl on every leaf face (cfl <= 1/2).
  double max_dt(double cfl = 0.5) const;

  /// The budget summed over every step so far.
  const VolumeBudget& total() const { return total_; }
  std::int64_t steps() const { return steps_; }

  /// Volume of fluid, the sum over leaves of c h^2.
  double volume() const;

private:
  void sweep(int d, double dt, VolumeBudget& budget);

  Tree& t_;
  Scalar c_, cc_;
  FaceVector uf_, flux_;
  std::int64_t steps_ = 0;
  VolumeBudget total_;
  std::vector<VolumeBudget> slots_;
  mutable std::vector<double> scratch_;
};

} // namespace qf::vof
