// The wavelet criterion (adapt/wavelet.hpp): the detail of smooth fields against its closed
// form, the detail as what coarsening and refining again loses (to the bit), a tanh front
// resolved to the tolerance and stable, coarsening back to min_level, the level bounds, and
// the same bits on 1 and 2 threads.
#include <quadflow/adapt/wavelet.hpp>
#include <quadflow/tree/iterate.hpp>
#include <quadflow/tree/tree.hpp>

#include "refine.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <vector>

namespace {

using qf::Decision;

template <class F> void set_leaves(qf::Tree& t, qf::Scalar s, F&& f) {
  const int B = t.block_size();
  for (const auto b : t.leaves())
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) t.at(s, b, i, j) = f(t.x(b, i), t.y(b, j));
}

void refine_uniform(qf::Tree& t, int level) {
  refine(t, level, level, [](double, double) { return false; });
}

// global cell index of cell i of block b along x (or y)
int global_index(const qf::Tree& t, std::int32_t b, int i, int d) {
  return t.topology().key(b).x[d] * t.block_size() + i;
}
// cells per side of the domain at the level of block b
int cells_across(const qf::Tree& t, std::int32_t b, int d) {
  return static_cast<int>(t.topology().extent(t.topology().key(b).level, d)) * t.block_size();
}
// whether the 3 x 3 coarse stencil of cell (i, j) reads no boundary ghost
bool interior(const qf::Tree& t, std::int32_t b, int i, int j) {
  for (int d = 0; d < 2; ++d) {
    const int g = global_index(t, b, d == 0 ? i : j, d), n = cells_across(t, b, d);
    if (g < 2 || g >= n - 2) return false;
  }
  return true;
}

// the front: tanh of the signed distance to a circle, width w
constexpr double cx = 0.47, cy = 0.52, radius = 0.3, width = 0.02;
double distance(double x, double y) { return std::hypot(x - cx, y - cy) - radius; }
double front(double x, double y) { return std::tanh(distance(x, y) / width); }

// smallest |distance| over the cells of block b
double block_distance(const qf::Tree& t, std::int32_t b) {
  double d = INFINITY;
  for (int j = 0; j < t.block_size(); ++j)
    for (int i = 0; i < t.block_size(); ++i) d = std::min(d, std::abs(distance(t.x(b, i), t.y(b, j))));
  return d;
}

qf::WaveletParams levels(int min_level, int max_level) {
  qf::WaveletParams p;
  p.min_level = min_level;
  p.max_level = max_level;
  return p;
}

struct FrontCase {
  explicit FrontCase(int block_size = 8) : tree{qf::Domain{}, {block_size, 9}} {}
  qf::Tree tree;
  qf::Scalar f = tree.add_scalar("f");
  std::vector<qf::WaveletField> fields{{f, 1e-2}};
  qf::WaveletParams params = levels(4, 9);
  qf::WaveletLoopStats adapt_to_front() {
    return qf::adapt_wavelet_to(tree, fields, params, [&](qf::Tree& t) { set_leaves(t, f, front); });
  }
};

double max_leaf(const qf::Tree& t, const std::vector<double>& per_block) {
  double m = 0.0;
  for (const auto b : t.leaves()) m = std::max(m, per_block[static_cast<std::size_t>(b)]);
  return m;
}

// Block sizes 2 (the cell tree: a root block is one 2 x 2 family) and 8.
class WaveletBlock : public testing::TestWithParam<int> {};
INSTANTIATE_TEST_SUITE_P(BlockSizes, WaveletBlock, testing::Values(2, 8));

} // namespace

// Bilinear prolongation from 2 x 2 means: for a quadratic the detail is h^2 |lap f| / 2 in
// every cell (h the cell's size). Per direction, the mean of two point values is
// g + h^2 g''/8 and linear interpolation at a quarter of the coarse spacing H = 2h adds
// 3 H^2 g''/32; a bilinear term is reproduced exactly; so prolong(restrict(f)) - f =
// (h^2/2)(f_xx + f_yy) / 2 * 2 = h^2 lap f / 2.
TEST_P(WaveletBlock, QuadraticDetailIsHalfHSquaredLaplacian) {
  const int B = GetParam();
  auto q = [](double x, double y) {
    return 0.7 * x * x - 0.4 * x * y + 1.3 * y * y + 0.2 * x - 0.5 * y + 0.1;
  };
  const double laplacian = 2 * 0.7 + 2 * 1.3;
  for (int level : {3, 5}) { // 3: roots only (the in-block parents); 5: parent blocks
    qf::Tree t(qf::Domain{0.0, 0.0, 0.25, 4, 4}, {B, 6});
    auto f = t.add_scalar("f"), e = t.add_scalar("e");
    refine_uniform(t, level);
    set_leaves(t, f, q);
    qf::wavelet_error(t, f, e);
    double worst = 0.0;
    int checked = 0;
    for (const auto b : t.leaves()) {
      ASSERT_EQ(t.level(b), level);
      const double expected = 0.5 * t.h(b) * t.h(b) * laplacian;
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i)
          if (interior(t, b, i, j)) {
            worst = std::max(worst, std::abs(t.at(e, b, i, j) - expected));
            ++checked;
          }
    }
    EXPECT_LT(worst, 1e-13) << "level " << level;
    EXPECT_GT(checked, 700);
  }
}

// Bilinear fields are reproduced: zero detail, also across resolution jumps (the ghosts
// prolonged from a coarser neighbour are exact too).
TEST_P(WaveletBlock, BilinearFieldHasNoDetail) {
  const int B = GetParam();
  qf::Tree t(qf::Domain{}, {B, 8});
  auto f = t.add_scalar("f"), e = t.add_scalar("e");
  refine(t, 4, 7, [](double x, double y) { return std::abs(std::hypot(x - 0.4, y - 0.55) - 0.25) < 0.03; });
  int coarsest = 99, finest = 0;
  for (const auto b : t.leaves())
    coarsest = std::min(coarsest, t.level(b)), finest = std::max(finest, t.level(b));
  ASSERT_GE(finest - coarsest, 2); // 3 at B = 2: with smaller blocks more levels fit
  set_leaves(t, f, [](double x, double y) { return 1.0 + 2.0 * x - 3.0 * y + 4.0 * x * y; });
  qf::wavelet_error(t, f, e);
  double worst = 0.0;
  for (const auto b : t.leaves())
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i)
        if (interior(t, b, i, j)) worst = std::max(worst, std::abs(t.at(e, b, i, j)));
  EXPECT_LT(worst, 1e-13);
}

// The field's own prolongation: with injection the detail of f = x is h / 2.
TEST(Wavelet, UsesTheFieldsProlongation) {
  qf::Tree t(qf::Domain{}, {8, 8});
  auto f = t.add_scalar("f", qf::intergrid_injection()), e = t.add_scalar("e");
  refine(t, 4, 6, [](double x, double) { return x < 0.5; });
  set_leaves(t, f, [](double x, double) { return x; });
  qf::wavelet_error(t, f, e);
  double worst = 0.0;
  for (const auto b : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) worst = std::max(worst, std::abs(t.at(e, b, i, j) - 0.5 * t.h(b)));
  EXPECT_LT(worst, 1e-14);
}

// A smooth periodic field: second order, and the expansion. Per direction (the 1D step of
// the tensor product, as above), prolong(restrict(g)) - g = h^2 g''/2 + s h^3 g'''/8 + O(h^4)
// at a child centre, s = -1 or +1 the side of the parent the child is on; in 2D the two
// directions add up to O(h^4). So e = |h^2 lap f / 2 + h^3 (sx f_xxx + sy f_yyy) / 8| to
// O(h^4): relative to h^2 max|lap f| / 2 the deviation is O(h^2).
TEST(Wavelet, SecondOrderForSmoothField) {
  const double k = 2.0 * std::numbers::pi;
  double previous = 0.0, previous_deviation = 0.0;
  for (int level : {5, 6, 7}) {
    qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 1, 1, true, true}, {8, 7});
    auto f = t.add_scalar("f"), e = t.add_scalar("e");
    refine_uniform(t, level);
    set_leaves(t, f, [&](double x, double y) { return std::sin(k * x) * std::cos(k * y); });
    qf::wavelet_error(t, f, e);
    const double h = 1.0 / (1 << level), scale = 0.5 * h * h * 2.0 * k * k; // h^2 max|lap f| / 2
    double max = 0.0, deviation = 0.0;
    for (const auto b : t.leaves())
      for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 8; ++i) {
          const double x = t.x(b, i), y = t.y(b, j);
          const double sx = (global_index(t, b, i, 0) & 1) ? 1.0 : -1.0;
          const double sy = (global_index(t, b, j, 1) & 1) ? 1.0 : -1.0;
          const double lap = -2.0 * k * k * std::sin(k * x) * std::cos(k * y);
          const double fxxx = -k * k * k * std::cos(k * x) * std::cos(k * y);
          const double fyyy = k * k * k * std::sin(k * x) * std::sin(k * y);
          const double closed = std::abs(0.5 * h * h * lap + h * h * h * (sx * fxxx + sy * fyyy) / 8.0);
          max = std::max(max, t.at(e, b, i, j));
          deviation = std::max(deviation, std::abs(t.at(e, b, i, j) - closed) / scale);
        }
    EXPECT_LT(deviation, 0.025 * std::pow(0.25, level - 5)) << "level " << level;
    if (previous > 0.0) {
      EXPECT_NEAR(previous / max, 4.0, 0.1) << "level " << level;
      EXPECT_NEAR(previous_deviation / deviation, 4.0, 0.4) << "level " << level;
    }
    std::printf("level %d: max detail %.4e (h^2 max|lap f|/2 = %.4e), deviation from the expansion %.2e\n",
                level, max, scale, deviation);
    previous = max;
    previous_deviation = deviation;
  }
}

// The detail of a leaf is exactly what coarsening its family and refining it again changes.
TEST_P(WaveletBlock, DetailIsWhatCoarseningThenRefiningLoses) {
  const int B = GetParam();
  FrontCase c(B);
  ASSERT_TRUE(c.adapt_to_front().converged);
  auto& t = c.tree;
  auto err = t.add_scalar("err");
  qf::wavelet_error(t, c.f, err);
  // a family of finest leaves next to a coarser leaf: there the leaves' own rings are
  // prolonged (and their 2 x 2 means are not the parent level's values), while the
  // parent's ring is all copies (by balance the parent has all its neighbours)
  const auto& topo = t.topology();
  std::int32_t first = -1;
  for (const auto b : t.leaves()) {
    if (t.level(b) != 9 || topo.key(b).x[0] % 2 || topo.key(b).x[1] % 2) continue;
    bool coarse_side = false;
    for (int c4 = 0; c4 < 4; ++c4)
      for (int d = 0; d < 9; ++d)
        coarse_side = coarse_side || topo.neighbour(b + c4, d) == qf::Tree::Topo::missing;
    if (coarse_side) {
      first = b;
      break;
    }
  }
  ASSERT_GE(first, 0);
  const auto parent_key = topo.key(topo.parent(first));
  qf::Tree u = t;
  std::vector<Decision> d(static_cast<std::size_t>(u.blocks()), Decision::keep);
  for (int c4 = 0; c4 < 4; ++c4) d[static_cast<std::size_t>(first + c4)] = Decision::coarsen;
  ASSERT_EQ(u.adapt(d).coarsened, 4);
  d.assign(static_cast<std::size_t>(u.blocks()), Decision::keep);
  d[static_cast<std::size_t>(u.topology().find(parent_key))] = Decision::refine;
  ASSERT_EQ(u.adapt(d).refined, 4);
  ASSERT_EQ(u.blocks(), t.blocks());
  double largest = 0.0;
  for (int c4 = 0; c4 < 4; ++c4) {
    const auto b = first + c4;
    const auto ub = u.topology().find(topo.key(b));
    ASSERT_GE(ub, 0);
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) {
        const double lost = std::abs(t.at(c.f, b, i, j) - u.at(c.f, ub, i, j));
        EXPECT_EQ(lost, t.at(err, b, i, j)) << "block " << b << " cell " << i << " " << j;
        largest = std::max(largest, lost);
      }
  }
  EXPECT_GT(largest, 0.0);
}

// A tanh front from a single root: the finest blocks along the front only, every leaf's
// detail under the tolerance, and a further call changes nothing.
TEST(Wavelet, ResolvesTanhFrontAndIsStable) {
  FrontCase c;
  const auto st = c.adapt_to_front();
  auto& t = c.tree;
  EXPECT_TRUE(st.converged);
  EXPECT_LE(st.passes, 8); // one refinement level per pass from 3 to 9, and the check
  std::vector<double> r;
  qf::wavelet_estimate(t, c.fields, r);
  const double worst = max_leaf(t, r);
  EXPECT_LT(worst, 1.0);
  // Where the finest level may be. A level-9 block exists because its level-8 parent had
  // detail > tol, and stays while the parent's detail is >= 2/3 tol. Far from the front
  // the detail of tanh(d / w) is h^2 |f''| / 2 ~ 4 (h / w)^2 exp(-2 |d| / w): on level 8
  // (h / w = 0.195) that is 2/3 tol = 0.0067 at |d| = 1.6 w. The parent's cells reach
  // 8 h_8 = 1.6 w further: no level-9 block has all its cells farther than 3.2 w; a margin
  // of 1 w for the estimate's crudeness.
  int finest = 0;
  double farthest_finest = 0.0;
  for (const auto b : t.leaves())
    if (t.level(b) == 9) {
      ++finest;
      farthest_finest = std::max(farthest_finest, block_distance(t, b));
    }
  EXPECT_GT(finest, 100);
  EXPECT_LT(farthest_finest, 4.2 * width);
  // Every family of leaves is there by the criterion (a member's or the parent's detail not
  // below 2/3 tol: it may not coarsen) or by balance (a member's neighbour has children).
  const auto& topo = t.topology();
  int by_balance = 0;
  for (const auto b : t.leaves()) {
    if (t.level(b) <= 4 || topo.key(b).x[0] % 2 || topo.key(b).x[1] % 2) continue;
    bool wanted = r[static_cast<std::size_t>(topo.parent(b))] >= 2.0 / 3.0, needed = false;
    for (int c4 = 0; c4 < 4; ++c4) {
      const auto s = b + c4;
      wanted = wanted || !topo.is_leaf(s) || r[static_cast<std::size_t>(s)] >= 2.0 / 3.0;
      for (int d = 0; d < 9; ++d) {
        const auto n = topo.neighbour(s, d);
        needed = needed || (n >= 0 && !topo.is_leaf(n));
      }
    }
    EXPECT_TRUE(wanted || needed) << "block " << b << " level " << t.level(b);
    by_balance += !wanted && needed;
  }
  EXPECT_GT(by_balance, 0);
  // every block the front crosses is of the finest level
  for (const auto b : t.leaves())
    if (block_distance(t, b) < 0.5 * t.h(b)) {
      EXPECT_EQ(t.level(b), 9);
    }
  const auto again = qf::adapt_wavelet(t, c.fields, c.params);
  EXPECT_EQ(again.refined, 0);
  EXPECT_EQ(again.coarsened, 0);
  std::printf(
      "front: %d passes, %lld leaf blocks (%d finest, %d families by balance only), worst e/tol %.3f, "
      "finest at |d| <= %.2f w\n",
      st.passes, static_cast<long long>(t.leaves().size()), finest, by_balance, worst,
      farthest_finest / width);
}

// A smooth field settles: the parent test keeps a coarsening from making a leaf that the
// next call refines (with the leaves' details alone this case alternates between two trees
// forever, 928 and 640 leaf blocks: details drop ~4x per level, so leaves with e in
// (tol/4, 2 tol/3) would coarsen into a parent with e > tol).
TEST(Wavelet, SmoothFieldSettles) {
  qf::Tree t(qf::Domain{}, {8, 9});
  auto f = t.add_scalar("f");
  const std::vector<qf::WaveletField> fields{{f, 1e-3}};
  auto init = [&](qf::Tree& u) {
    // zero normal derivative at the walls, as the default boundary condition (Neumann 0):
    // the mirrored ghosts continue the field smoothly
    set_leaves(u, f, [](double x, double y) {
      return std::cos(3.0 * std::numbers::pi * x) * std::cos(2.0 * std::numbers::pi * y);
    });
  };
  const auto st = qf::adapt_wavelet_to(t, fields, levels(3, 9), init);
  EXPECT_TRUE(st.converged);
  EXPECT_EQ(st.total.coarsened, 0);
  for (int n = 0; n < 3; ++n) {
    init(t);
    const auto again = qf::adapt_wavelet(t, fields, levels(3, 9));
    EXPECT_EQ(again.refined + again.coarsened, 0);
  }
  std::vector<double> r;
  qf::wavelet_estimate(t, fields, r);
  EXPECT_LT(max_leaf(t, r), 1.0);
}

// Without the front the tree goes back to min_level, one level per call.
TEST(Wavelet, CoarsensBackToMinLevel) {
  FrontCase c;
  ASSERT_TRUE(c.adapt_to_front().converged);
  auto& t = c.tree;
  set_leaves(t, c.f, [](double, double) { return 1.0; });
  int calls = 0;
  for (;; ++calls) {
    const auto st = qf::adapt_wavelet(t, c.fields, c.params);
    EXPECT_EQ(st.refined, 0);
    if (st.coarsened == 0) break;
    ASSERT_LT(calls, 20);
  }
  EXPECT_EQ(calls, 9 - 4);
  for (const auto b : t.leaves()) {
    EXPECT_EQ(t.level(b), 4);
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) EXPECT_EQ(t.at(c.f, b, i, j), 1.0);
  }
}

// min_level refines everywhere; a max_level below the tree's coarsens what is finer.
TEST(Wavelet, LevelBounds) {
  FrontCase c;
  c.params = levels(5, 9);
  const auto st = qf::adapt_wavelet_to(c.tree, c.fields, c.params, [&](qf::Tree& t) {
    set_leaves(t, c.f, [](double, double) { return 0.0; });
  });
  EXPECT_TRUE(st.converged);
  for (const auto b : c.tree.leaves()) EXPECT_EQ(c.tree.level(b), 5);
  c.params = levels(4, 9);
  ASSERT_TRUE(c.adapt_to_front().converged);
  c.params.max_level = 7;
  for (int n = 0; n < 3; ++n) qf::adapt_wavelet(c.tree, c.fields, c.params);
  int at7 = 0;
  for (const auto b : c.tree.leaves()) {
    EXPECT_LE(c.tree.level(b), 7);
    at7 += c.tree.level(b) == 7;
  }
  EXPECT_GT(at7, 0);
  EXPECT_THROW(qf::adapt_wavelet(c.tree, c.fields, levels(4, 10)), std::invalid_argument);
  EXPECT_THROW(qf::adapt_wavelet(c.tree, c.fields, levels(8, 7)), std::invalid_argument);
  const std::vector<qf::WaveletField> bad{{c.f, 0.0}};
  EXPECT_THROW(qf::adapt_wavelet(c.tree, bad, c.params), std::invalid_argument);
}

// A forced region (the silo's outlet) holds its level where the field has no detail at all,
// and everything away from it stays at min_level; the forced blocks do not coarsen later.
TEST(Wavelet, ForcedRegionHoldsItsLevel) {
  FrontCase c;
  c.params.forced = {{0.45, 0.0, 0.55, 0.05, 8}};
  const auto constant = [&](qf::Tree& t) { set_leaves(t, c.f, [](double, double) { return 1.0; }); };
  ASSERT_TRUE(qf::adapt_wavelet_to(c.tree, c.fields, c.params, constant).converged);
  auto& t = c.tree;
  const auto overlaps = [&](std::int32_t b) {
    const double h = t.h(b), x0 = t.x(b, 0) - 0.5 * h, y0 = t.y(b, 0) - 0.5 * h;
    return x0 < 0.55 && 0.45 < x0 + 8 * h && y0 < 0.05 && 0.0 < y0 + 8 * h;
  };
  int forced = 0;
  for (const auto b : t.leaves()) {
    if (overlaps(b)) {
      EXPECT_EQ(t.level(b), 8);
      ++forced;
    }
    // beyond the 2:1 grading of the region (four levels down, within a few block sizes of
    // it) the tree is at min_level
    if (std::abs(t.x(b, 4) - 0.5) > 0.4 || t.y(b, 4) > 0.4) {
      EXPECT_EQ(t.level(b), 4);
    }
  }
  EXPECT_GT(forced, 0);
  const auto st = qf::adapt_wavelet(t, c.fields, c.params);
  EXPECT_EQ(st.refined + st.coarsened, 0);
  c.params.forced = {{0.55, 0.0, 0.45, 0.05, 8}};
  EXPECT_THROW(qf::adapt_wavelet(t, c.fields, c.params), std::invalid_argument);
}

namespace {
// adapt to the front, move it for a few calls, then smooth it out: the keys, the field
// (every block, rings included) and the estimate after each stage
struct Outcome {
  std::vector<qf::Key<2>> keys;
  qf::Array data;
  std::vector<double> estimate;
};
Outcome run_sequence() {
  FrontCase c;
  c.adapt_to_front();
  auto& t = c.tree;
  Outcome r;
  auto record = [&] {
    std::vector<double> e;
    qf::wavelet_estimate(t, c.fields, e);
    r.estimate.insert(r.estimate.end(), e.begin(), e.end());
    r.keys.insert(r.keys.end(), t.topology().keys().begin(), t.topology().keys().end());
    r.data.insert(r.data.end(), t.data(c.f).begin(), t.data(c.f).end());
  };
  for (int step = 1; step <= 3; ++step) {
    set_leaves(t, c.f, [&](double x, double y) { return front(x - 0.01 * step, y); });
    qf::adapt_wavelet(t, c.fields, c.params);
  }
  record();
  set_leaves(t, c.f, [](double x, double y) { return 0.1 * std::sin(6 * x + 2 * y); });
  for (int n = 0; n < 2; ++n) qf::adapt_wavelet(t, c.fields, c.params);
  record();
  return r;
}
} // namespace

TEST(Wavelet, SameBitsOnOneAndTwoThreads) {
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const Outcome one = run_sequence();
  omp_set_num_threads(2);
  const Outcome two = run_sequence();
  omp_set_num_threads(threads);
  ASSERT_EQ(one.keys.size(), two.keys.size());
  EXPECT_TRUE(std::equal(one.keys.begin(), one.keys.end(), two.keys.begin()));
  ASSERT_EQ(one.data.size(), two.data.size());
  EXPECT_EQ(std::memcmp(one.data.data(), two.data.data(), one.data.size() * sizeof(double)), 0);
  ASSERT_EQ(one.estimate.size(), two.estimate.size());
  EXPECT_EQ(std::memcmp(one.estimate.data(), two.estimate.data(), one.estimate.size() * sizeof(double)), 0);
  EXPECT_GT(one.keys.size(), 1500u); // enough blocks for the loops to run on both threads
}
