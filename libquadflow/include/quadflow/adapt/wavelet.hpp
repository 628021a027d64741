// The wavelet adaptivity criterion (Basilisk's adapt_wavelet) on the block tree.
//
// Criterion. The error of a cell is its wavelet detail: how far its value is from what the
// next coarser grid would give back by prolongation,
//     e = | f - prolong(restrict(f)) |,
// restrict the field's own restriction (the mean of 2 x 2 children by default) and prolong
// the field's own prolongation (bilinear by default, Tree::intergrid). For a leaf block b of
// tree level k >= 1 the coarser grid is its parent block p exactly as the tree holds it:
// p's interior is the restriction of its children (restrict_all) and p's ring is the tree's
// ghost fill at level k - 1 (copies of same-level neighbours, which by 2:1 balance p all has,
// and boundary conditions). e is then |f_b - what Tree::prolong(f, b)
// would write|: bit for bit what coarsening b's family and refining it again would lose, and
// what a refinement of the coarser grid would produce (tests/unit/test_wavelet.cpp checks
// the bits). Root blocks (k = 0) have no parent block: their cells are grouped into 2 x 2
// parents inside the block, the parents next to the block restricted from the block's
// ghost ring (two layers: one parent layer), and prolonged from those.
//
// Decision per leaf block (levels are cell levels, as Tree::level and TreeOptions), with
// min_level raised to the level of every forced region the block overlaps (capped by
// max_level):
//   refine   if level < min_level, or if some cell has e > tolerance for some field and
//            level < max_level;
//   coarsen  if level > max_level, or if level > min_level and every cell of the block has
//            e < coarsen_fraction * tolerance for every field, AND so has every cell of the
//            parent block (its own detail against the grandparent grid);
//   keep     otherwise (NaN in a field compares false both ways: such blocks are kept).
// The tree then coarsens a family only if all four leaves ask and 2:1 balance allows, one
// level per call, and balances refinements by refining more (Tree::adapt).
//
// Choices.
//  * The parent test in `coarsen` is Basilisk's (a parent is coarsened only if its own
//    too_fine flag, from its own detail, survives its children). Without it the criterion
//    oscillates: for a smooth field the detail drops ~4x per level, so a family whose
//    leaves have e in (tol/4, 2 tol/3) would be coarsened into a leaf with e ~ 4e > tol,
//    refined at the next call, coarsened again, and so on. With it, a coarsening never makes
//    a leaf that the next call refines (the parent's detail does not change when its
//    children go: same restriction, same ring).
//  * The coarser grid of a block next to a coarser neighbour is the parent block with the
//    tree's ring, not the 2 x 2 means of the block's own ghost ring (there prolonged from
//    the coarse neighbour, and bilinear prolongation does not conserve means): so the
//    estimate is what the tree would actually do, at the cost of a restriction and a ring
//    fill of every level (Basilisk restricts every level too) instead of the leaves' fill.
//    The two agree to the bit away from resolution jumps; at them they differ by O(h^2 f'')
//    (6% of the tolerance on the tanh front of the tests).
//  * Walls: the ring beyond a side is the field's boundary condition, at the parent's level
//    as the tree fills it. A field whose normal derivative the condition contradicts (the
//    default Neumann 0 on a sloped field) has an O(h) detail at the wall and is refined
//    there to max_level, as in Basilisk: give criterion fields their true conditions.
//  * One adaptation per call, as Basilisk per time step. Looping adapt_wavelet on the same
//    data brings no information: new blocks hold prolonged values, and their detail is the
//    interpolant's, not the field's (with bilinear prolongation, restriction of prolonged
//    values does not return the parent, and the detail of prolonged data is h^2 lap/2 of
//    the coarse data: as large as a smooth field's true detail, blind to what the coarse
//    grid did not resolve). The loop would refine on an extrapolation of the coarse data,
//    up to max_level in one call, at the price of an estimate and a rebuild per level.
//    Refinement from a coarse tree to a field known in closed form (initial conditions) is
//    adapt_wavelet_to below: set the field anew, adapt, repeat until nothing changes,
//    Basilisk's `do {...} while (adapt_wavelet(...).nf)`. In time stepping one call per
//    step moves the finest region by up to one level per step (a refined block is
//    reconsidered, with its new data, at the next step), enough when features move less
//    than a block per step.
//  * The criterion fields are restricted (every refined block) and their rings refilled
//    (levels >= 1 one layer deep, the depth a 3 x 3 prolongation reads; roots two): their
//    leaf values are not touched. Other fields only follow the adaptation (Tree::adapt).
//  * Deterministic: every block's estimate is computed alone, in a fixed order, into its
//    own slot; no reductions across blocks, no maps, no allocation inside the block loops.
#pragma once

#include "quadflow/tree/tree.hpp"

#include <span>
#include <vector>

namespace qf {

/// A criterion field and its tolerance on the detail (same units as the field).
struct WaveletField {
  Scalar field;
  double tolerance = 0.0; ///< > 0
};

/// A region held at (at least) a level whatever the details say: the silo's outlet.
struct ForcedRegion {
  double x0, y0, x1, y1; ///< the rectangle; a leaf block overlapping it is held
  int level;             ///< at least this cell level there (capped by max_level)
};

struct WaveletParams {
  int min_level = 0;                   ///< coarsest cell level (below the root's means the root's)
  int max_level = -1;                  ///< finest cell level; -1: the tree's max_level
  double coarsen_fraction = 2.0 / 3.0; ///< coarsen where e < this * tolerance (Basilisk's 1/1.5)
  /// blocks overlapping a region refine to its level and do not coarsen below it: a local
  /// min_level
  std::vector<ForcedRegion> forced;
};

/// Per block (leaf or refined, indexed by block): the largest e / tolerance over the cells of
/// the block and the fields (NaN if a NaN is met). Restricts the fields and fills their rings.
void wavelet_estimate(Tree& tree, std::span<const WaveletField> fields, std::vector<double>& per_block);

/// The detail e of every leaf cell of f, written to the leaf cells of `out` (another field):
/// for tests and plots. Restricts f and fills its rings.
void wavelet_error(Tree& tree, Scalar f, Scalar out);

/// The decision per block (leaves flagged, other blocks `keep`), as the header says; to be
/// combined with other criteria before Tree::adapt.
void wavelet_decisions(Tree& tree, std::span<const WaveletField> fields, const WaveletParams& params,
                       std::vector<Decision>& per_block);

/// One adaptation by the wavelet criterion: wavelet_decisions, then Tree::adapt.
AdaptStats adapt_wavelet(Tree& tree, std::span<const WaveletField> fields, const WaveletParams& params);

struct WaveletLoopStats {
  AdaptStats total;       ///< blocks refined and coarsened over all passes, leaves at the end
  int passes = 0;         ///< adaptations done
  bool converged = false; ///< the last pass changed nothing
};

/// Adapt to fields that init(tree) sets on every leaf (initial conditions): repeat
/// {init(tree); adapt_wavelet} until a pass changes nothing or max_passes are done. On
/// return init has set the leaves of the final tree.
template <class Init>
WaveletLoopStats adapt_wavelet_to(Tree& tree, std::span<const WaveletField> fields,
                                  const WaveletParams& params, Init&& init, int max_passes = 64) {
  WaveletLoopStats st;
  while (st.passes < max_passes) {
    init(tree);
    const AdaptStats a = adapt_wavelet(tree, fields, params);
    ++st.passes;
    st.total.refined += a.refined;
    st.total.coarsened += a.coarsened;
    st.total.leaves = a.leaves;
    if (a.refined == 0 && a.coarsened == 0) {
      st.converged = true;
      return st;
    }
  }
  init(tree);
  return st;
}

} // namespace qf
