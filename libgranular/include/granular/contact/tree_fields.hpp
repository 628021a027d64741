// The grains' coarse-grained fields on a quadtree: the averages of contact/coarse_grain.hpp
// over squares whose size follows the flow, written as the continuum solver's snapshots.
//
// A leaf cell of side h = n c (c the finest cell, n = 2^(finest level - its level)) takes
// the averages over its n x n squares of a CoarseGrainer whose squares are the tree's finest
// cells, as one square (CoarseGrainer::average: the sums are added before they are divided).
// So each leaf holds exactly what a uniform grid of its own side would give there: phi, u,
// v, p, p_contact, p_kinetic.
//
// Which leaves: Basilisk's wavelet criterion (adapt/wavelet.hpp) on u and v, from the root
// cells up (adapt_wavelet_to: set every leaf from the squares, adapt, until nothing
// changes). The flowing region is refined to the finest cells, the static bulk and the air
// above the pile stay coarse, where the larger squares average more grains and more force
// chains. The velocity alone decides: at the finest squares (one or two grains) phi and the
// contact stress fluctuate from square to square by more than any useful tolerance, and a
// criterion on them would refine the whole pile.
#pragma once

#include "granular/contact/coarse_grain.hpp"

#include <quadflow/adapt/wavelet.hpp>
#include <quadflow/tree/tree.hpp>

namespace granular::contact {

/// The coarse-grained fields of a tree (add_grain_fields).
struct GrainFields {
  qf::Scalar phi, u, v, p, p_contact, p_kinetic;
};

/// Add the fields phi, u, v, p, p_contact, p_kinetic to the tree.
GrainFields add_grain_fields(qf::Tree& tree);

/// A CoarseGrainer whose squares are the finest cells (level max_level, cell levels as
/// qf::Tree) of a tree on `domain`, over the whole domain, clipped to the region [x_lo,
/// x_hi] x [y_lo, oo): it samples the grains before the tree is made.
CoarseGrainer finest_cell_grainer(const qf::Domain& domain, int max_level, double x_lo, double x_hi,
                                  double y_lo);

/// Adapt the tree to the grainer's velocity (tolerance in the velocity's units) and set
/// every leaf's fields from its squares. `fine` must be finest_cell_grainer of the tree's
/// domain and max_level.
qf::WaveletLoopStats coarse_grain_onto(qf::Tree& tree, const GrainFields& fields, const CoarseGrainer& fine,
                                       double velocity_tolerance);

} // namespace granular::contact
