// The grains' coarse-grained fields on a quadtree: see contact/tree_fields.hpp.
#include "granular/contact/tree_fields.hpp"

#include <cmath>
#include <stdexcept>

namespace granular::contact {

GrainFields add_grain_fields(qf::Tree& tree) {
  return {tree.add_scalar("phi"), tree.add_scalar("u"),         tree.add_scalar("v"),
          tree.add_scalar("p"),   tree.add_scalar("p_contact"), tree.add_scalar("p_kinetic")};
}

CoarseGrainer finest_cell_grainer(const qf::Domain& d, int max_level, double x_lo, double x_hi, double y_lo) {
  const int cells_per_box = 1 << max_level;
  const double cell = d.box / cells_per_box;
  return CoarseGrainer(d.x0, d.y0, cell, d.nx * cells_per_box, d.ny * cells_per_box, x_lo, x_hi, y_lo);
}

qf::WaveletLoopStats coarse_grain_onto(qf::Tree& tree, const GrainFields& f, const CoarseGrainer& fine,
                                       double velocity_tolerance) {
  const int finest = tree.max_level();
  const qf::Domain& d = tree.domain();
  if (std::abs(fine.cell() - d.box / (1 << finest)) > 1e-12 * d.box || fine.x0() != d.x0 || fine.y0() != d.y0)
    throw std::invalid_argument("coarse_grain_onto: the grainer's squares are not the tree's finest cells");
  const int B = tree.block_size();
  const auto set_leaves = [&](qf::Tree& t) {
    for (const auto b : t.leaves()) {
      const auto& key = t.topology().key(b);
      const int n = 1 << (finest - t.level(b)); // finest squares per cell side
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i) {
          const CoarseCell c = fine.average((key.x[0] * B + i) * n, (key.x[1] * B + j) * n, n);
          t.at(f.phi, b, i, j) = c.phi;
          t.at(f.u, b, i, j) = c.u;
          t.at(f.v, b, i, j) = c.v;
          t.at(f.p, b, i, j) = c.p();
          t.at(f.p_contact, b, i, j) = c.p_contact();
          t.at(f.p_kinetic, b, i, j) = c.p_kinetic();
        }
    }
  };
  const qf::WaveletField criterion[] = {{f.u, velocity_tolerance}, {f.v, velocity_tolerance}};
  qf::WaveletParams params;
  params.max_level = finest;
  return qf::adapt_wavelet_to(tree, criterion, params, set_leaves);
}

} // namespace granular::contact
