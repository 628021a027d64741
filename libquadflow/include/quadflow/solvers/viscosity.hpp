// The implicit viscous operator on the adaptive tree, a vector problem on the multigrid
// cycle:
//     div(2 eta D(u)) + lambda u = b,      D(u) = (grad u + grad u^T) / 2
// for u = (u, v), eta a cell field (the viscosity the rheology sets per cell), lambda a cell
// field (-rho / dt for a backward-Euler step, <= 0). Componentwise
//     d/dx(2 eta du/dx) + d/dy(tau) + lambda u = b_u,   tau = eta (du/dy + dv/dx)
//     d/dx(tau) + d/dy(2 eta dv/dy) + lambda v = b_v
// Finite volumes as in Poisson, on the faces of the leaf tiling (owned once, synchronised):
// the normal stresses 2 eta du_n/dn on the faces, the shear stress tau at the cell vertices,
// averaged to a face from its two ends. Why the vertices: the shear part is then the
// gradient of the sum over vertices of eta (du/dy + dv/dx)^2, a square, so the discrete
// operator is symmetric and negative definite for any eta, like the continuous one. (A
// collocated shear with face-averaged cross derivatives, as Basilisk writes it, is not
// symmetric: across a jump of eta its cross terms outweigh the diagonal, and the relaxation
// stalled at a contrast of 1e2 and diverged at 1e6 when measured.) The face and vertex
// viscosities are harmonic means of the 2 and 4 cells (what keeps a soft cell beside a
// stiff one soft, and carries a layered shear flow's stress exactly), computed once per
// refresh(). eta is the solver's own copy of the caller's field, prolonged by injection:
// across a resolution jump a ghost takes the coarse cell's viscosity.
//   Or the caller gives the viscosities where the stresses are (StressPoints: a law
// evaluated at the faces and vertices, ns/rheology.hpp): they replace the harmonic means on
// the leaf blocks, every face and vertex of each leaf as that block sees it (a face or
// vertex a block shares with a neighbour is the block's own value, as the harmonic means
// are formed from the block's own ring). The coarse levels of the rediscretised cycle keep
// the harmonic means of the restricted cell eta (they only precondition); the Galerkin
// levels are products of the leaf stencils, so they follow the given values.
//
// Relaxation is coupled Gauss-Seidel: each cell's u is updated from the x-equation with the
// current v around it, then its v from the y-equation, so the cross terms are implicit in the solve (never
// lagged from an old time level). The coarsest level, the root blocks' grid, is solved directly: its
// operator, cross terms and boundary conditions included, is assembled by probing the level's stencil with
// coloured unit vectors (solvers/coarse.hpp) and factorised. Coarse levels: eta and lambda volume-averaged
// (rediscretised), or with params.galerkin the Galerkin products of solvers/galerkin.hpp, which viscosity
// contrasts of 1e4 to 1e6 need. At resolution jumps the ghosts are the tree's bilinear prolongations
// (conservative, second order overall; Poisson's quadratic jump ghost is not applied to the vector yet).
#pragma once

#include "quadflow/solvers/coarse.hpp"
#include "quadflow/solvers/galerkin.hpp"
#include "quadflow/solvers/multigrid.hpp"
#include "quadflow/tree/tree.hpp"

#include <memory>
#include <string>
#include <vector>

namespace qf {

/// Values at the points where the viscous stresses are computed: the faces (normal
/// stresses) and the cell vertices (the shear stress) of the leaf blocks. Given to the solver
/// as viscosities, in place of its harmonic means (both fields or neither).
struct StressPoints {
  /// on every face of every leaf block, in the tree's per-block face layout (eta, not 2 eta)
  FaceVector faces;
  /// at the lower-left vertex of every cell of every leaf block, and at the vertices one
  /// beyond the block on its right and top (i, j = 0 .. B: the vertex of cell c stored at c,
  /// in the ghost ring for i or j = B)
  Scalar vertices;
  bool given() const { return faces.id >= 0 && vertices.id >= 0; }
};

/// A pair of new transient fields of the tree in that layout, named name.faces and
/// name.vertices (recomputed at every use: they are not carried through adaptations).
StressPoints add_stress_points(Tree& tree, const std::string& name);

class Viscosity {
public:
  /// u: the velocity (its boundary conditions, per component, are the problem's); b: the
  /// right-hand side; eta: the cell viscosity (its boundary conditions give its ghosts:
  /// Neumann, the default, extends it outwards); lambda: optional (0); at: optional
  /// viscosities at the faces and vertices of the leaves (the harmonic means of eta there if
  /// not given). refresh() reads them again.
  Viscosity(Tree& tree, Vector u, Vector b, Scalar eta, Scalar lambda = {}, StressPoints at = {});
  ~Viscosity();
  Viscosity(const Viscosity&) = delete;
  Viscosity& operator=(const Viscosity&) = delete;

  MGStats solve(const MGParams& params = {});
  /// After an adaptation of the tree, or new values of eta or lambda (every time step of a
  /// flow whose viscosity changes): the coefficients, the coarsest level, the Galerkin
  /// stencils. The work fields stay (fields of the tree, they follow adaptations). With
  /// keep_preconditioner, on the tree of the last full refresh: the coefficients of every
  /// level follow the new values, the Galerkin stencils and the coarsest level's
  /// factorisations stay those of the last full refresh (a preconditioner for a nearby
  /// operator: the Krylov solves still solve the current one).
  void refresh(bool keep_preconditioner = false);
  /// An immobile solid: `solid` is 1 in its cells, 0 elsewhere (on the leaves; restricted
  /// here). The caller holds u = 0 there (a lambda that dominates: a penalty); the faces and
  /// vertices between solid and fluid become no-slip walls on the faces (solid_no_slip in
  /// viscosity.cpp), at every level. Takes effect at the next refresh().
  void set_solid(Scalar solid) { solid_ = solid; }
  /// BiCGStab preconditioned by one cycle (solvers/krylov.hpp), for jumps of eta
  MGStats solve_bicgstab(const MGParams& params = {});
  /// CG preconditioned by one symmetric V(nu, nu) cycle (solvers/krylov.hpp)
  MGStats solve_cg(const MGParams& params = {});
  /// the residual on the leaves (both components); returns its max norm
  double residual();

  // the verbs of the multigrid cycle (solvers/multigrid.hpp) and of BiCGStab (krylov.hpp)
  Tree& tree() { return t_; }
  std::vector<Scalar> unknown() const { return {u_.x, u_.y}; }
  std::vector<Scalar> residual_fields() const { return {r_.x, r_.y}; }
  std::vector<Scalar> work_vector(int k);
  std::vector<Scalar> correction_fields() const { return {e_.x, e_.y}; }
  void apply(const std::vector<Scalar>& in, const std::vector<Scalar>& out);
  int depth() const;
  void restrict_residual();
  void coarse_solve();
  void prolong_correction(int k);
  void relax(int k, bool coarser = true, bool refined = true);
  void apply_correction();

private:
  void setup_coarse();
  void compute_coefficients();
  /// the Galerkin hierarchy CG is preconditioned with, built on first use
  GalerkinMG& galerkin();
  /// relax and coarse_solve on the Galerkin stencils (params.galerkin) or the rediscretised
  void use_galerkin(bool on);
  void leaf_stencils(std::int32_t b, double* out) const;
  double residual_of(Vector u, Vector b, Vector r);
  /// the level-k operator (the relaxation's stencil) applied to (in.x, in.y), on the level's
  /// blocks, into (out.x, out.y); the ghosts of `in` filled for the cut at k
  void apply_level(int k, Vector in, Vector out);

  Tree& t_;
  Vector u_, b_, r_, e_, probe_, image_;
  FaceVector flux_u_, flux_v_;
  Scalar eta_given_, eta_, lambda_; // eta as given, and our copy (injected across jumps)
  FaceVector face_eta_;             // 2 eta on the faces of every block
  Scalar vertex_eta_;               // eta at the cells' lower-left vertices, every block
  Vector inverse_diagonal_;         // 1 / the two equations' diagonals (times h^2), every block
  StressPoints given_;              // the caller's face and vertex viscosities, if any
  Scalar solid_;                    // an immobile solid's cells (1), if any
  std::unique_ptr<CoarseSolver> coarse_;
  std::unique_ptr<GalerkinMG> galerkin_;
  bool galerkin_built_ = false, galerkin_mode_ = false;
  bool coarse_built_ = false; // the rediscretised coarsest level, made at its first use after a full refresh
  std::vector<double> scratch_;
  std::vector<Vector> krylov_; // BiCGStab's vectors, made on first use
};

} // namespace qf
