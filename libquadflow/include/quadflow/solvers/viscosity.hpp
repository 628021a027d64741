// The implicit viscous operator on the adaptive tree, a vector problem on the multigrid
// cycle:
//     div(2 eta D(u)) + lambda u = b,      D(u) = (grad u + grad u^T) / 2
// for u = (u, v), eta a face field (viscosity on x- and y-faces), lambda a cell field
// (-rho / dt for a backward-Euler step, <= 0). Componentwise
//     d/dx(2 eta du/dx) + d/dy(eta (du/dy + dv/dx)) + lambda u = b_u
//     d/dx(eta (du/dy + dv/dx)) + d/dy(2 eta dv/dy) + lambda v = b_v
// Finite volumes as in Poisson: on each face of the leaf tiling, computed once by its owner
// and synchronised (a coarse face carries the mean of the fine densities), the normal
// stress 2 eta du_n/dn from the two cells beside the face and the shear stress
// eta (du_t/dn + du_n/dt), whose tangential derivative averages the centred differences of
// the two cells beside the face (a 2 x 3 stencil, so the corner ghosts are read). At
// resolution jumps the ghosts are the tree's bilinear prolongations (conservative, second
// order overall; the quadratic jump ghost of Poisson is not applied to the vector yet).
//
// Relaxation is coupled Gauss-Seidel: each cell's u is updated from the x-equation with the
// current v of its neighbours, then its v from the y-equation, so the cross terms are
// implicit in the solve (never lagged from an old time level). The coarsest level, the root
// blocks' grid, is solved directly: its operator (cross terms and boundary conditions
// included) is assembled by probing the same stencil with coloured unit vectors (9 colours
// per component: every 3 x 3 neighbourhood sees each colour once) and factorised once.
// Coarse coefficients as in Poisson: eta restricted as face means, lambda as volume means.
//
// Limit, measured: with smooth or mildly varying eta the V(0, 4) cycle converges in 8-10
// cycles, but across a jump of eta the cross terms (whose coefficient is the difference of
// the eta of two faces, and which make the operator non-symmetric) outweigh the diagonal:
// at eta contrasts of 1e2 and more the plain cycle stalls or diverges. The stiff cases of
// the silo (contrast 1e6) need a symmetric shear discretisation or a Krylov wrapper first.
#pragma once

#include "quadflow/solvers/multigrid.hpp"
#include "quadflow/tree/tree.hpp"

#include <memory>
#include <vector>

namespace qf {

class Viscosity {
public:
  /// u: the velocity (its boundary conditions, per component, are the problem's); b: the
  /// right-hand side; eta: face viscosities; lambda: optional (0).
  Viscosity(Tree& tree, Vector u, Vector b, FaceVector eta, Scalar lambda = {});
  ~Viscosity();
  Viscosity(const Viscosity&) = delete;
  Viscosity& operator=(const Viscosity&) = delete;

  MGStats solve(const MGParams& params = {});
  /// the residual on the leaves (both components); returns its max norm
  double residual();

  // the verbs of the multigrid cycle
  int depth() const;
  void restrict_residual();
  void coarse_solve();
  void prolong_correction(int k);
  void relax(int k);
  void apply_correction();

private:
  struct Coarse;
  void setup_coarse();
  /// the level-k operator (the relaxation's stencil) applied to (in.x, in.y), on the level's
  /// blocks, into (out.x, out.y); the ghosts of `in` filled for the cut at k
  void apply_level(int k, Vector in, Vector out);

  Tree& t_;
  Vector u_, b_, r_, e_, probe_, image_;
  FaceVector eta_, flux_u_, flux_v_;
  Scalar lambda_;
  std::vector<std::vector<std::int32_t>> level_blocks_;
  std::unique_ptr<Coarse> coarse_;
  std::vector<double> scratch_;
};

} // namespace qf
