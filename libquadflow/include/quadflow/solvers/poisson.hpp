// Poisson-Helmholtz on the adaptive tree:   div(alpha grad a) + lambda a = b
//
// Finite volumes on the leaves: the flux density alpha (a_c - a_nb) / h through each face of
// the leaf tiling is computed once, on the face's owner (the fine side at a resolution jump,
// where the coarse neighbour is seen through the prolonged ghost); a coarse face carries the
// mean of the fine densities on it (Tree::sync_faces). So the flux through a coarse face is
// the sum of the fluxes through the fine faces that make it up, exactly: the discrete
// divergence is conservative, and summed over the leaves it telescopes to the boundary.
//
// Geometric multigrid on the tree's own levels (solvers/multigrid.hpp): the level-k grid
// is the tree cut at level k (its blocks of level k and the leaves coarser than k, Basilisk's
// "level or leaf"), relaxed by Gauss-Seidel inside each block with the ghosts of the cut
// tree held for the sweep (blocks relax independently: parallel, and the same bits for any
// thread count). Coarse coefficients: alpha on a coarse face is the mean of the fine faces'
// alpha on it, i.e. the face sum per unit length (restriction of the face field), not an
// average of cell values, which fails with contrasts of 1e6; lambda is volume-averaged.
// Level 0, the root blocks' grid, is solved directly (solvers/coarse.hpp: the stencil probed
// into a matrix, factorised once by solvers/level0_lu.hpp).
// The correction obeys the homogeneous version of a's boundary conditions.
//
// Pure Neumann (or periodic) problems without lambda need a compatible right-hand side (zero
// integral); the coarsest level is then solved for the zero-mean correction and the
// solution is returned with zero mean.
//
// A Poisson lives as long as the run: its work fields (residual, correction, flux, the
// Krylov vectors) are fields of the tree, named after the unknown, and follow every
// adaptation; what depends on the tree's shape or the coefficients (the factorised
// coarsest level, the Galerkin stencils) is made at construction and again by refresh(),
// which the caller calls after an adaptation or a change of alpha or lambda.
//
// The unknown's boundary conditions are a's (set on the tree); alpha may be omitted (1)
// and lambda too (0). sync_faces is applied to alpha, so its copies on shared faces and on
// refined blocks follow its owners'.
#pragma once

#include "quadflow/solvers/coarse.hpp"
#include "quadflow/solvers/galerkin.hpp"
#include "quadflow/solvers/multigrid.hpp"
#include "quadflow/tree/tree.hpp"

#include <memory>
#include <vector>

namespace qf {

class Poisson {
public:
  Poisson(Tree& tree, Scalar a, Scalar b, FaceVector alpha = {}, Scalar lambda = {});
  ~Poisson();
  Poisson(const Poisson&) = delete;
  Poisson& operator=(const Poisson&) = delete;

  /// Multigrid V-cycles until the residual's max norm meets the tolerance or the cap
  /// (MGStats::converged false: the caller decides what that means).
  MGStats solve(const MGParams& params = {});

  /// After an adaptation of the tree, or new values of alpha or lambda.
  void refresh();

  /// BiCGStab preconditioned by one V-cycle per application, for high coefficient
  /// contrasts: MGStats::iterations counts its iterations (two V-cycles each), cycles the
  /// V-cycles; max_cycles caps the iterations. (BiCGStab rather than CG: the quadratic ghost
  /// at resolution jumps makes the operator non-symmetric there.)
  MGStats solve_bicgstab(const MGParams& params = {});
  /// CG preconditioned by one symmetric V(nu, nu) cycle (solvers/krylov.hpp)
  MGStats solve_cg(const MGParams& params = {});

  /// The residual b - (div(alpha grad a) + lambda a) on the leaves, into residual_field();
  /// returns its max norm.
  double residual();
  Scalar residual_field() const { return r_; }
  /// The flux densities alpha grad a of the last residual evaluation (after a solve: of the
  /// solution) on every face of the leaf tiling, synchronised: the projection's gradient.
  FaceVector flux() const { return flux_; }

  // the verbs of the multigrid cycle (solvers/multigrid.hpp) and of BiCGStab (krylov.hpp)
  Tree& tree() { return t_; }
  std::vector<Scalar> unknown() const { return {a_}; }
  std::vector<Scalar> residual_fields() const { return {r_}; }
  std::vector<Scalar> work_vector(int k);
  std::vector<Scalar> correction_fields() const { return {e_}; }
  void apply(const std::vector<Scalar>& in, const std::vector<Scalar>& out);
  int depth() const;
  void restrict_residual();
  void coarse_solve();
  void prolong_correction(int k);
  void relax(int k, bool coarser = true, bool refined = true);
  void apply_correction();

private:
  void setup_coarse();
  /// the Galerkin hierarchy (solvers/galerkin.hpp), built on first use
  GalerkinMG& galerkin();
  void leaf_stencils(std::int32_t b, double* out) const;
  /// relax and coarse_solve on the Galerkin stencils (params.galerkin) or the rediscretised
  void use_galerkin(bool on);
  /// out = the level-k operator (what relax solves) on in
  void apply_level(int k, Scalar in, Scalar out);
  template <class Op> void for_each_equation(std::int32_t b, Scalar f, Op&& op) const;
  double residual_of(Scalar a, Scalar b, Scalar r);
  void set_inverse_diagonal();

  Tree& t_;
  Scalar a_, b_, lambda_, r_, e_, probe_, image_; // probe, image: the coarse setup's work
  Scalar inverse_diagonal_;                       // 1 / diag of relax's equations (refresh)
  FaceVector alpha_, flux_;
  std::unique_ptr<CoarseSolver> coarse_;
  std::unique_ptr<GalerkinMG> galerkin_;
  bool galerkin_built_ = false, galerkin_mode_ = false;
  bool own_alpha_ = false; // alpha omitted: 1, a field of our own
  bool singular_ = false;  // pure Neumann or periodic without lambda: a is fixed to zero mean
  std::vector<double> scratch_;
  std::vector<Scalar> krylov_; // BiCGStab's vectors, made on first use
};

} // namespace qf
