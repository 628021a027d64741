// Topology under thousands of random refine/coarsen steps (fixed seeds): after each one the
// leaves tile the domain, 2:1 balance holds across faces and corners, neighbour relations are
// symmetric, and storage is in Z order. The checks do not trust the topology's own neighbour
// arrays: balance is checked by locating, with find() alone, the leaf just beyond each side
// and corner of every leaf.
#include <quadflow/tree/topology.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

namespace {

template <int D> using Topo = qf::Topology<D>;

/// the leaf containing the region of key `fine`, found with find() alone: climb to the
/// deepest existing ancestor
template <int D> std::int32_t leaf_at(const Topo<D>& t, qf::Key<D> fine) {
  for (auto k = fine;; k = k.parent()) {
    const auto b = t.find(k);
    if (b >= 0) return t.is_leaf(b) ? b : -1; // an existing non-leaf would contain a finer leaf
    if (k.level == 0) return -1;
  }
}

template <int D> void check_invariants(const Topo<D>& t) {
  const int depth = t.depth();
  // storage: (level, morton) strictly increasing; level ranges consistent
  for (std::int32_t b = 1; b < t.size(); ++b) ASSERT_TRUE(qf::storage_less<D>(t.key(b - 1), t.key(b)));
  for (int l = 0; l <= depth; ++l)
    for (std::int32_t b = t.level_begin(l); b < t.level_begin(l + 1); ++b) ASSERT_EQ(t.key(b).level, l);
  // families, parents
  for (std::int32_t b = 0; b < t.size(); ++b) {
    const auto& k = t.key(b);
    if (k.level > 0) {
      ASSERT_EQ(t.key(t.parent(b)), k.parent());
      ASSERT_FALSE(t.is_leaf(t.parent(b)));
    }
    if (!t.is_leaf(b)) {
      for (int c = 0; c < Topo<D>::children; ++c) ASSERT_EQ(t.key(t.first_child(b) + c), k.child(c));
    }
  }
  // leaves in Z order; their volumes tile the domain exactly (sums of powers of two)
  const auto leaves = t.leaves();
  double volume = 0.0;
  for (std::size_t n = 0; n < leaves.size(); ++n) {
    if (n) {
      ASSERT_LT(t.key(leaves[n - 1]).zorder(depth), t.key(leaves[n]).zorder(depth));
    }
    ASSERT_TRUE(t.is_leaf(leaves[n]));
    volume += std::ldexp(1.0, -D * t.key(leaves[n]).level);
  }
  std::size_t leaf_count = 0;
  for (std::int32_t b = 0; b < t.size(); ++b) leaf_count += t.is_leaf(b);
  ASSERT_EQ(leaf_count, leaves.size());
  ASSERT_EQ(volume, static_cast<double>(t.root_count()));
  // neighbours: symmetric, right keys, and the 2:1 balance by independent lookup
  for (std::int32_t b = 0; b < t.size(); ++b) {
    const auto& k = t.key(b);
    for (int d = 0; d < Topo<D>::neighbourhood; ++d) {
      if (d == Topo<D>::self) continue;
      auto o = Topo<D>::offset(d);
      bool inside;
      const auto q = t.shifted(k, o, inside);
      const auto nb = t.neighbour(b, d);
      if (!inside) {
        ASSERT_EQ(nb, Topo<D>::outside);
        continue;
      }
      ASSERT_EQ(nb, t.find(q));
      if (nb >= 0) {
        std::array<int, D> back{};
        for (int c = 0; c < D; ++c) back[c] = -o[c];
        ASSERT_EQ(t.neighbour(nb, Topo<D>::direction(back)), b);
      } else {
        ASSERT_EQ(nb, Topo<D>::missing);
      }
      if (!t.is_leaf(b)) continue;
      // the leaves touching this side/corner of leaf b: at most one level apart
      const int fine = std::min(k.level + 2, t.max_level());
      // the finest-level key just across: shift by one block at that level
      qf::Key<D> across = k;
      for (int l = k.level; l < fine; ++l) {
        int c = 0;
        for (int e = 0; e < D; ++e) c |= (o[e] > 0 ? 1 : 0) << e;
        across = across.child(c);
      }
      across = t.shifted(across, o, inside);
      if (!inside) continue;
      const auto other = leaf_at<D>(t, across);
      ASSERT_GE(other, 0);
      ASSERT_LE(std::abs(t.key(other).level - k.level), 1) << "2:1 balance broken";
    }
  }
}

template <int D>
void random_walk(std::array<int, D> roots, std::array<bool, D> periodic, int max_level, int steps,
                 unsigned seed) {
  Topo<D> t(roots, periodic, max_level);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::size_t max_blocks = 0;
  for (int s = 0; s < steps; ++s) {
    std::vector<char> refine(static_cast<std::size_t>(t.size()), 0), coarsen(refine.size(), 0);
    // a refinement front (a sphere whose centre drifts) plus noise, so that the tree both
    // grows and shrinks, at every level, without growing without bound
    const double cx = 0.5 + 0.3 * std::cos(0.05 * s), cy = 0.5 + 0.3 * std::sin(0.07 * s);
    for (std::int32_t b = 0; b < t.size(); ++b) {
      if (!t.is_leaf(b)) continue;
      const auto& k = t.key(b);
      const double size = std::ldexp(1.0, -k.level);
      double r2 = 0.0;
      for (int d = 0; d < D; ++d) {
        const double c = (k.x[d] + 0.5) * size - (d == 0 ? cx : d == 1 ? cy : 0.5);
        r2 += c * c;
      }
      const bool front = std::abs(std::sqrt(r2) - 0.4) < size;
      const double noise = u(rng);
      refine[b] = (front && noise < 0.7) || noise < 0.003;
      coarsen[b] = !front && noise > 0.1;
    }
    t.build(t.adapted(refine, coarsen));
    max_blocks = std::max<std::size_t>(max_blocks, static_cast<std::size_t>(t.size()));
    check_invariants<D>(t);
    if (::testing::Test::HasFatalFailure()) {
      ADD_FAILURE() << "at step " << s << " seed " << seed;
      return;
    }
  }
  EXPECT_GT(t.depth(), 1) << "the walk should have refined";
  EXPECT_GT(max_blocks, static_cast<std::size_t>(t.root_count()));
  std::printf("max blocks %zu final %d depth %d\n", max_blocks, t.size(), t.depth());
}

} // namespace

TEST(Topology, UniformForestHasRootsOnly) {
  Topo<2> t({3, 2}, {false, false}, 5);
  EXPECT_EQ(t.size(), 6);
  EXPECT_EQ(t.leaves().size(), 6u);
  check_invariants<2>(t);
}

TEST(Topology, RefineOneLeafBalancesNeighbours) {
  Topo<2> t({1, 1}, {false, false}, 6);
  // refine the block at the lower-left corner down to level 4: balance refines around it
  for (int l = 0; l < 4; ++l) {
    std::vector<char> r(static_cast<std::size_t>(t.size()), 0), c(r.size(), 0);
    r[static_cast<std::size_t>(t.find(qf::Key<2>{l, {0, 0}}))] = 1;
    t.build(t.adapted(r, c));
  }
  check_invariants<2>(t);
  EXPECT_GE(t.find(qf::Key<2>{4, {0, 0}}), 0);
  // a leaf at level 4 in the corner: the level-3 blocks around its parent exist
  EXPECT_GE(t.find(qf::Key<2>{3, {1, 1}}), 0);
}

TEST(Topology, CoarseningIsRefusedWhereBalanceNeedsTheFamily) {
  Topo<2> t({1, 1}, {false, false}, 6);
  for (int l = 0; l < 3; ++l) {
    std::vector<char> r(static_cast<std::size_t>(t.size()), 0), c(r.size(), 0);
    r[static_cast<std::size_t>(t.find(qf::Key<2>{l, {0, 0}}))] = 1;
    t.build(t.adapted(r, c));
  }
  const auto before = t.size();
  // ask every leaf of level 2 to coarsen: the family next to the level-3 leaves must stay
  std::vector<char> r(static_cast<std::size_t>(t.size()), 0), c(r.size(), 0);
  for (auto b : t.leaves())
    if (t.key(b).level == 2) c[b] = 1;
  t.build(t.adapted(r, c));
  check_invariants<2>(t);
  EXPECT_GE(t.find(qf::Key<2>{2, {0, 0}}), 0);
  EXPECT_LE(t.size(), before);
}

TEST(Topology, RandomWalk2D) { random_walk<2>({3, 2}, {false, false}, 5, 2000, 1); }
TEST(Topology, RandomWalk2DPeriodicX) { random_walk<2>({2, 1}, {true, false}, 6, 500, 2); }
TEST(Topology, RandomWalk2DPeriodicXY) { random_walk<2>({1, 1}, {true, true}, 5, 500, 3); }
TEST(Topology, RandomWalk3D) { random_walk<3>({1, 1, 1}, {false, false, false}, 3, 200, 4); }
