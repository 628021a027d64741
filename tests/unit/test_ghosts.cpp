// Ghost values two cells deep (sides, corners, diagonals) reproduce linear fields exactly:
// Dirichlet and Neumann sides, Dirichlet and Neumann segments whose edges cut coarse faces,
// periodic sides, and resolution jumps (prolonged ghosts) all at once.
#include <quadflow/tree/iterate.hpp>
#include <quadflow/tree/tree.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace {

using qf::Decision;
using qf::Side;

/// Refine towards a circle (and the lower-left corner) a few times: many resolution jumps,
/// some of them at the domain's sides and corners.
void refine_circle(qf::Tree& t, double cx, double cy, double r, int times) {
  for (int n = 0; n < times; ++n)
    t.adapt_cells([&](std::int32_t b, int i, int j) {
      const double d = std::hypot(t.x(b, i) - cx, t.y(b, j) - cy) - r;
      const bool corner = t.x(b, i) < 0.1 && t.y(b, j) < 0.1;
      return (std::abs(d) < 2 * t.h(b) || corner) && t.level(b) < t.max_level() ? Decision::refine
                                                                                : Decision::keep;
    });
}

/// every ghost of every leaf within the halo equals f at its centre
template <class F>
void expect_ghosts_exact(const qf::Tree& t, qf::Scalar s, F&& f, double tol, qf::Halo halo = {}) {
  const int B = t.block_size(), G = halo.depth;
  int checked = 0;
  double worst = 0.0;
  for (const auto b : t.leaves())
    for (int j = -G; j < B + G; ++j)
      for (int i = -G; i < B + G; ++i) {
        if (i >= 0 && i < B && j >= 0 && j < B) continue;
        const bool corner = (i < 0 || i >= B) && (j < 0 || j >= B);
        if (corner && !halo.corners) continue;
        const double err = std::abs(t.at(s, b, i, j) - f(t.x(b, i), t.y(b, j)));
        worst = std::isnan(err) ? err : std::max(worst, err); // a NaN must not hide
        if (std::isnan(worst)) break;
        ++checked;
      }
  EXPECT_LT(worst, tol) << "over " << checked << " ghosts";
}

int count_jumps(const qf::Tree& t) {
  int jumps = 0;
  for (const auto b : t.leaves())
    for (int d = 0; d < qf::Tree::Topo::neighbourhood; ++d)
      jumps += t.topology().neighbour(b, d) == qf::Tree::Topo::missing;
  return jumps;
}

/// f at the centres of every leaf cell
template <class F> void set_leaves(qf::Tree& t, qf::Scalar s, F&& f) {
  const int B = t.block_size();
  for (const auto b : t.leaves())
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) t.at(s, b, i, j) = f(t.x(b, i), t.y(b, j));
}

// Block sizes 2 (a ring as wide as the block: ghosts next to a coarser neighbour read its
// ghost ring), 4 and 8.
class GhostsBlock : public testing::TestWithParam<int> {};
INSTANTIATE_TEST_SUITE_P(BlockSizes, GhostsBlock, testing::Values(2, 4, 8));

} // namespace

TEST_P(GhostsBlock, LinearFieldExactWithSidesSegmentsAndJumps) {
  // 2 x 1 root boxes, finest level 6
  qf::Tree t(qf::Domain{-0.3, 0.2, 1.0, 2, 1}, {GetParam(), 6});
  refine_circle(t, 0.6, 0.7, 0.3, 3);
  ASSERT_GT(count_jumps(t), 20);

  auto f = [](double x, double y) { return 1.0 + 2.0 * x - 3.0 * y; };
  auto s = t.add_scalar("f");
  set_leaves(t, s, f);
  t.set_bc(s, Side::left, qf::dirichlet(f));
  t.set_bc(s, Side::right, qf::neumann(2.0));  // df/dn = df/dx
  t.set_bc(s, Side::top, qf::neumann(-3.0));   // df/dn = df/dy
  t.set_bc(s, Side::bottom, qf::neumann(3.0)); // df/dn = -df/dy
  // segments of the bottom whose edges cut cells at every level but the finest
  t.set_bc(s, Side::bottom, 0.1 + 1e-3, 0.7 + 3e-3, qf::dirichlet(f));
  t.set_bc(s, Side::bottom, 1.1 + 2e-3, 1.3, qf::dirichlet(f));
  t.set_bc(s, Side::bottom, 0.3, 0.4 + 1e-3, qf::neumann(3.0));
  ASSERT_EQ(t.bc(s, Side::bottom).pieces().size(), 7u);
  t.fill_ghosts(s);
  expect_ghosts_exact(t, s, f, 1e-12);
}

TEST_P(GhostsBlock, LinearFieldExactAfterCoarseningToo) {
  qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 1, 2}, {GetParam(), 7});
  refine_circle(t, 0.5, 1.0, 0.4, 4);
  // coarsen the inside of the circle again: jumps move
  t.adapt_cells([&](std::int32_t b, int i, int j) {
    return std::hypot(t.x(b, i) - 0.5, t.y(b, j) - 1.0) < 0.3 ? Decision::coarsen : Decision::keep;
  });
  ASSERT_GT(count_jumps(t), 20);
  auto f = [](double x, double y) { return -0.5 + 0.25 * x + 4.0 * y; };
  auto s = t.add_scalar("f");
  set_leaves(t, s, f);
  for (auto side : {Side::left, Side::right, Side::bottom, Side::top}) t.set_bc(s, side, qf::dirichlet(f));
  t.fill_ghosts(s);
  expect_ghosts_exact(t, s, f, 1e-12);
}

TEST_P(GhostsBlock, PeriodicSidesCopyAcrossTheDomain) {
  // periodic in x: f linear in y is periodic; Dirichlet in y
  const int B = GetParam();
  qf::Tree t(qf::Domain{0.0, 0.0, 0.5, 3, 2, true, false}, {B, 7});
  refine_circle(t, 0.05, 0.5, 0.3, 3); // the circle crosses the periodic side
  ASSERT_GT(count_jumps(t), 20);
  auto f = [](double, double y) { return 2.0 - 5.0 * y; };
  auto s = t.add_scalar("f");
  set_leaves(t, s, f);
  t.set_bc(s, Side::bottom, qf::dirichlet(f));
  t.set_bc(s, Side::top, qf::neumann(-5.0));
  t.fill_ghosts(s);
  expect_ghosts_exact(t, s, f, 1e-12);

  // a field periodic in x but not linear: ghosts beyond the periodic sides equal the cells
  // they copy, at the same level
  auto g = t.add_scalar("g");
  set_leaves(t, g, [](double x, double y) { return std::sin(2 * M_PI * x / 1.5) + y; });
  t.fill_ghosts(g);
  const auto& topo = t.topology();
  const int west = qf::Tree::Topo::direction({-1, 0});
  int wrapped = 0;
  for (const auto b : t.leaves()) {
    if (topo.key(b).x[0] != 0) continue;
    const auto nb = topo.neighbour(b, west);
    if (nb < 0) continue;
    ++wrapped;
    for (int j = 0; j < B; ++j)
      for (int k = 1; k <= 2; ++k) EXPECT_EQ(t.at(g, b, -k, j), t.at(g, nb, B - k, j));
  }
  EXPECT_GT(wrapped, 0);
}

TEST(Ghosts, SegmentStraddlingACoarseFaceTakesTheLengthWeightedMean) {
  // one root block of 4 x 4 cells of size 0.25: the Dirichlet segment [0.2, 0.3) cuts the
  // faces of cells 0 and 1 of the bottom row
  qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 1, 1}, {4, 2});
  auto s = t.add_scalar("s");
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) t.at(s, 0, i, j) = 1.0;
  t.set_bc(s, Side::bottom, qf::neumann(0.0));
  t.set_bc(s, Side::bottom, 0.2, 0.3, qf::dirichlet(3.0));
  t.fill_ghosts(s);
  // cell 0: [0, 0.25), 0.05 of it Dirichlet (ghost 2*3 - 1 = 5), the rest Neumann (ghost 1)
  EXPECT_NEAR(t.at(s, 0, 0, -1), (0.05 * 5.0 + 0.2 * 1.0) / 0.25, 1e-14);
  EXPECT_NEAR(t.at(s, 0, 1, -1), (0.05 * 5.0 + 0.2 * 1.0) / 0.25, 1e-14);
  EXPECT_EQ(t.at(s, 0, 2, -1), 1.0);
  EXPECT_EQ(t.at(s, 0, 3, -1), 1.0);
}

TEST_P(GhostsBlock, PartialHalosFillExactlyWhatTheyPromise) {
  // NaN everywhere outside leaf interiors first: a fill that read an unfilled value would
  // leave a NaN in what it promises
  for (const qf::Halo halo : {qf::Halo{1, false}, qf::Halo{2, false}, qf::Halo{1, true}, qf::Halo{2, true}}) {
    qf::Tree t(qf::Domain{-0.3, 0.2, 1.0, 2, 1}, {GetParam(), 7});
    refine_circle(t, 0.6, 0.7, 0.3, 4);
    auto f = [](double x, double y) { return 1.0 + 2.0 * x - 3.0 * y; };
    auto s = t.add_scalar("f");
    std::fill(t.data(s).begin(), t.data(s).end(), std::nan(""));
    set_leaves(t, s, f);
    t.set_bc(s, Side::left, qf::dirichlet(f));
    t.set_bc(s, Side::right, qf::neumann(2.0));
    t.set_bc(s, Side::top, qf::neumann(-3.0));
    t.set_bc(s, Side::bottom, qf::dirichlet(f));
    t.set_bc(s, Side::bottom, 0.1, 0.7 + 3e-3, qf::neumann(3.0));
    t.fill_ghosts(s, halo);
    SCOPED_TRACE("depth " + std::to_string(halo.depth) + (halo.corners ? " with corners" : " faces only"));
    expect_ghosts_exact(t, s, f, 1e-12, halo);
  }
  qf::Tree t(qf::Domain{}, {8, 8});
  auto s = t.add_scalar("s");
  EXPECT_THROW(t.fill_ghosts(s, qf::Halo{3, true}), std::invalid_argument);
}
