// Galerkin multigrid on the tree's levels: the preconditioner for coefficients that jump by
// 1e4 to 1e6 (the viscous operator of a granular flow, eta from 1e-2 to 1e4 times its floor).
//
// A rediscretised coarse operator (coefficients averaged, any average) fails there: across a
// jump its coarse correction overshoots and the cycle diverges, and as a preconditioner it
// is not even definite, so CG breaks down (measured with arithmetic, harmonic, geometric
// and max averages of eta). The Galerkin operator A_{k-1} = R A_k P does not: with
// R = P^T / 4 (the transpose in the volume-weighted inner product) a coarse correction is
// the A-orthogonal projection of the error, never an overshoot, and the symmetric V-cycle
// is a symmetric definite preconditioner for CG.
//
// Levels: the level-k grid is the blocks of tree level k, leaves and refined. Each cell
// holds its stencil: C x C couplings (C components: 1 for a scalar problem, 2 for the
// velocity) to the cells within a radius of 1 (leaves: the problem's own stencil, given by
// the caller) or 2 (refined blocks: the Galerkin product of bilinear prolongation, the
// children's stencils and full weighting, which reaches two coarse cells). Where a level's
// neighbour block is missing (the region is coarser), its ghosts are the prolongation of the
// coarser level's correction, as the tree fills them, and the Galerkin product sees them
// through the same prolongation. Boundary conditions (homogeneous, for the correction) are
// folded into the stencils: a coupling to a ghost beyond a side is moved onto the interior
// cell it mirrors, times the ghost's factor (-1 Dirichlet, +1 Neumann, the length-weighted
// mix on a face that straddles segments), read from the tree's own ghost fill.
//
// The cycle is V(nu, nu): down from the finest level, each level relaxes (point-coupled
// Gauss-Seidel inside each block, blocks in parallel with their ghosts held) from a zero
// correction and hands its residual down by full weighting (to the refined blocks below,
// and to the coarser leaves beside its region, which the prolongation also reads); level 0
// is solved directly (its stencils assembled into a matrix, solvers/level0_lu.hpp); up
// again, each level adds the prolonged coarser correction and relaxes in the reverse order.
// The leaves' correction is the preconditioned residual.
#pragma once

#include "quadflow/tree/tree.hpp"

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

namespace qf {

class GalerkinMG {
public:
  /// The stencils of the cells of leaf block b into out: for cell i + j B, row component m,
  /// column component n, offset (dx, dy) in [-1, 1]^2, the coefficient at
  /// out[(((i + j B) C + m) C + n) 9 + (dy + 1) 3 + dx + 1], the operator per unit area
  /// (a residual is f - sum coefficient x value). Ghost positions are allowed; beyond a
  /// side they are folded here.
  using LeafStencil = std::function<void(std::int32_t b, double* out)>;

  /// e, f, work: C fields each (the correction, the right-hand side, scratch), with the
  /// homogeneous boundary conditions of the problem.
  GalerkinMG(Tree& tree, Fields e, Fields f, Fields work);
  ~GalerkinMG();
  GalerkinMG(const GalerkinMG&) = delete;
  GalerkinMG& operator=(const GalerkinMG&) = delete;

  /// The leaves' stencils from the problem, the coarse ones by Galerkin products, and the
  /// factorised level 0. Call again when the problem's coefficients change.
  void build(const LeafStencil& leaf_stencil);

  /// One V(nu, nu) cycle on the right-hand side f held on the leaves; the correction is
  /// left in e on the leaves. Returns the relaxations done.
  long cycle(int nu);

  /// The sawtooth's verbs on the same stencils (solvers/multigrid.hpp): one relaxation of
  /// the tree cut at level k (its level-k blocks and the coarser leaves, relaxed together
  /// with the cut's ghosts; only its refined blocks with `refined_only`, the caller relaxing
  /// the leaves on its own formula with the ghosts filled here, at least `leaves_halo`
  /// deep; without `coarser`, the rings of the cut's level-k blocks only, Tree::level_plan),
  /// and the exact solve of level 0 (f into e).
  void relax_cut(int k, bool refined_only = false, Halo leaves_halo = Halo{2, true}, bool coarser = true);
  void solve_level0();
  /// the leaf blocks of the cut at level k
  const std::vector<std::int32_t>& leaves_of_cut(int k) const {
    return cut_leaves_[static_cast<std::size_t>(k)];
  }

  /// out = A_k in on the blocks of level k (with in's ghosts filled for the level), the
  /// level's stencils: for tests that compare them with the problem's own operator.
  void apply_level(int k, const Fields& in, const Fields& out);

private:
  struct Coarse;
  int radius(std::int32_t b) const { return radius_[static_cast<std::size_t>(b)]; }
  const double* stencil(std::int32_t b) const { return coef_.data() + offset_[static_cast<std::size_t>(b)]; }
  void fold_boundaries(std::int32_t b, double* st) const;
  void galerkin(std::int32_t p);
  /// the level-(k + 1) cell at fine coordinates (X, Y) of refined-or-not block p's area (its
  /// children's, or a refined neighbour's when beyond p): false where there is none
  bool fine_cell(std::int32_t p, int X, int Y, std::int32_t& q, int& i, int& j) const;
  void relax(int k, bool reverse);
  void relax_blocks(const std::int32_t* list, std::int32_t first, std::int64_t count, bool reverse);
  void residual(int k);
  void restrict_to(int k);
  void prolong_add(int k);
  void fill(int k);

  Tree& t_;
  int C_;
  Fields e_, f_, w_;
  std::vector<Scalar> fold_;         // per component: the ghosts' factors beyond the sides
  std::vector<std::int64_t> offset_; // per block: where its stencils start in coef_
  std::vector<int> radius_;
  std::vector<std::vector<std::int32_t>> cut_leaves_,
      cut_refined_; // per cut: its leaf / refined blocks          // per block: its stencils' reach, 1 or 2
  std::vector<double> coef_; // all stencils
  std::unique_ptr<Coarse> coarse_;
};

} // namespace qf
