// The grains' fields on a quadtree (contact/tree_fields.hpp), against exact values (units
// d = 1, g = 1, mass = area):
//   - a square of n x n small squares (CoarseGrainer::average) gives what a grainer of the
//     large square gives, every field, to round-off: a small pile stepped with contacts,
//     then given random velocities;
//   - a lattice of grains 32 d wide and 128 d tall sheared in a layer at y = 64 (u =
//     (0.25 + tanh((y - 64) / 2)) sqrt(g d)), on four root boxes of 32 d: the tree is refined to its
//     finest cells (1 d) across the layer and stays at its root cells (4 d) in the boxes
//     away from it, and the leaves hold the grains' area and momentum to round-off (sum phi
//     h^2 = grain area, sum phi u h^2 = sum m u / rho: mass = area).
#include <granular/contact/coarse_grain.hpp>
#include <granular/contact/system.hpp>
#include <granular/contact/tree_fields.hpp>

#include "report.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

namespace {

using granular::contact::CoarseCell;
using granular::contact::CoarseGrainer;
using granular::contact::Params;
using granular::contact::Segment;
using granular::contact::System;

constexpr double pi = 3.14159265358979323846;

TEST(ContactTreeFields, LargeSquaresAreTheSumsOfTheirSmallOnes) {
  Params p;
  p.dt = 1e-3;
  System s(p);
  s.add_wall(Segment{0, 0, 8, 0});
  // six columns of five disks of radii 0.4 to 0.5, stepped until they press on each other
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 5; ++j)
      s.add_disk(1.0 + 1.1 * i + 0.05 * j, 0.5 + 1.02 * j, 0.4 + 0.02 * ((i + j) % 6), 1.0);
  for (int n = 0; n < 200; ++n) s.step();
  std::uint64_t state = 12345; // random velocities on top of the contacts' stresses
  auto next = [&] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) / 9007199254740992.0 - 0.5;
  };
  for (std::size_t k = 0; k < s.disks().size(); ++k) s.disks().vx[k] = next(), s.disks().vy[k] = next();
  // region clipped on the right and at the bottom, so that some squares are cut
  CoarseGrainer small(0.0, -0.5, 1.0, 8, 8, 0.0, 7.3, -0.2), large(0.0, -0.5, 2.0, 4, 4, 0.0, 7.3, -0.2);
  small.add(s), large.add(s);
  ASSERT_FALSE(s.contacts().empty());
  const auto cells = large.cells();
  double worst = 0.0, scale = 0.0;
  for (int J = 0; J < 4; ++J)
    for (int I = 0; I < 4; ++I) {
      const CoarseCell a = small.average(2 * I, 2 * J, 2), &b = cells[static_cast<std::size_t>(J * 4 + I)];
      const double pairs[][2] = {{a.x, b.x},     {a.y, b.y},     {a.area, b.area}, {a.phi, b.phi},
                                 {a.u, b.u},     {a.v, b.v},     {a.sxx, b.sxx},   {a.syy, b.syy},
                                 {a.sxy, b.sxy}, {a.kxx, b.kxx}, {a.kyy, b.kyy},   {a.kxy, b.kxy}};
      for (const auto& q : pairs) {
        worst = std::max(worst, std::abs(q[0] - q[1]));
        scale = std::max(scale, std::abs(q[1]));
      }
    }
  EXPECT_GT(scale, 1.0); // the stresses of the pressed pile
  EXPECT_LT(worst, 1e-13 * scale);
  RecordProperty("worst_difference", sci(worst));
}

TEST(ContactTreeFields, LeavesRefineOnTheShearLayerAndHoldTheGrains) {
  Params p;
  p.gx = p.gy = 0.0;
  System s(p);
  double area = 0.0, momentum = 0.0;
  for (int j = 0; j < 128; ++j)
    for (int i = 0; i < 32; ++i) {
      const double x = 0.5 + i, y = 0.5 + j, r = 0.45;
      const auto id = s.add_disk(x, y, r, pi * r * r);
      const std::size_t k = s.index_of(id);
      s.disks().vx[k] = 0.25 + std::tanh((y - 64.0) / 2.0);
      area += pi * r * r;
      momentum += pi * r * r * s.disks().vx[k];
    }
  // root boxes of 32 d, blocks of 8 cells: root cells of 4 d (level 3), finest 1 d (5)
  qf::Tree tree(qf::Domain{0.0, 0.0, 32.0, 1, 4}, qf::TreeOptions{8, 5});
  const auto fields = granular::contact::add_grain_fields(tree);
  CoarseGrainer fine =
      granular::contact::finest_cell_grainer(tree.domain(), tree.max_level(), 0.0, 32.0, 0.0);
  fine.add(s);
  const auto st = granular::contact::coarse_grain_onto(tree, fields, fine, 0.05);
  EXPECT_TRUE(st.converged);
  double held_area = 0.0, held_momentum = 0.0;
  int layer_coarse = 0, far_fine = 0;
  for (const auto b : tree.leaves()) {
    const double h = tree.h(b);
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) {
        const double y = tree.y(b, j), phi = tree.at(fields.phi, b, i, j);
        held_area += phi * h * h;
        held_momentum += phi * tree.at(fields.u, b, i, j) * h * h;
        if (std::abs(y - 64.0) < 2.0 && tree.level(b) != 5) ++layer_coarse;
        if (std::abs(y - 64.0) > 32.0 && tree.level(b) != 3) ++far_fine;
      }
  }
  std::printf("%zu leaf blocks (uniform 1 d: 64); area %.15g of %.15g, momentum %.15g of %.15g\n",
              tree.leaves().size(), held_area, area, held_momentum, momentum);
  EXPECT_EQ(layer_coarse, 0);
  EXPECT_EQ(far_fine, 0);
  EXPECT_LT(tree.leaves().size(), 64u);
  EXPECT_NEAR(held_area, area, 1e-12 * area);
  EXPECT_NEAR(held_momentum, momentum, 1e-12 * std::abs(momentum));
  RecordProperty("leaf_blocks", static_cast<int>(tree.leaves().size()));
}

} // namespace
