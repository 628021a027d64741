// Fields on the tree: restriction conserves integrals to round-off, bilinear prolongation is
// second order, adaptation carries fields, faces are owned once and synchronised, and
// reductions give the same bits on 1 and 2 threads.
#include <quadflow/tree/iterate.hpp>
#include <quadflow/tree/tree.hpp>

#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <set>
#include <tuple>

namespace {

using qf::Decision;

void refine_circle(qf::Tree& t, double cx, double cy, double r, int times) {
  for (int n = 0; n < times; ++n)
    t.adapt_cells([&](std::int32_t b, int i, int j) {
      const double d = std::hypot(t.x(b, i) - cx, t.y(b, j) - cy) - r;
      return std::abs(d) < 2 * t.h(b) && t.level(b) < t.max_level() ? Decision::refine : Decision::keep;
    });
}

/// Ten rounds of random refinements (35 % of the leaves) and coarsenings (15 %).
void adapt_at_random(qf::Tree& t, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int n = 0; n < 10; ++n) {
    std::vector<Decision> d(static_cast<std::size_t>(t.blocks()), Decision::keep);
    for (const auto b : t.leaves()) {
      const double r = u(rng);
      d[b] = r < 0.35 ? Decision::refine : r > 0.85 ? Decision::coarsen : Decision::keep;
    }
    t.adapt(d);
  }
}

/// The same condition on every side that is not periodic, for each field.
void set_walls(qf::Tree& t, std::initializer_list<qf::Scalar> fields, const qf::BC& bc) {
  for (auto side : {qf::Side::left, qf::Side::right, qf::Side::bottom, qf::Side::top}) {
    const bool periodic = qf::normal_direction(side) == 0 ? t.domain().periodic_x : t.domain().periodic_y;
    if (!periodic)
      for (const auto f : fields) t.set_bc(f, side, bc);
  }
}

template <class F> void set_leaves(qf::Tree& t, qf::Scalar s, F&& f) {
  const int B = t.block_size();
  for (const auto b : t.leaves())
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) t.at(s, b, i, j) = f(t.x(b, i), t.y(b, j));
}

double smooth(double x, double y) { return std::sin(2.1 * x + 0.3) * std::cos(1.7 * y - 0.2) + 0.1 * x * y; }

// Block sizes 2 (the cell tree: ghost rings as wide as the blocks) and 8.
class TreeBlock : public testing::TestWithParam<int> {};
INSTANTIATE_TEST_SUITE_P(BlockSizes, TreeBlock, testing::Values(2, 8));

} // namespace

TEST(Tree, RejectsBadOptions) {
  EXPECT_THROW(qf::Tree(qf::Domain{}, {6, 8}), std::invalid_argument);   // not a power of two
  EXPECT_THROW(qf::Tree(qf::Domain{}, {1, 8}), std::invalid_argument);   // below 2
  EXPECT_THROW(qf::Tree(qf::Domain{}, {128, 8}), std::invalid_argument); // above 64
  EXPECT_THROW(qf::Tree(qf::Domain{}, {8, 2}), std::invalid_argument);   // max_level < log2 B
  EXPECT_THROW(qf::Tree(qf::Domain{0, 0, -1.0, 1, 1}, {}), std::invalid_argument);
  EXPECT_THROW(qf::Tree(qf::Domain{0, 0, 1.0, 0, 1}, {}), std::invalid_argument);
  qf::Tree t(qf::Domain{}, {});
  t.add_scalar("p");
  EXPECT_THROW(t.add_scalar("p"), std::invalid_argument);
  EXPECT_EQ(t.find_scalar("p").id, 0);
  EXPECT_EQ(t.find_scalar("q").id, -1);
  EXPECT_THROW(t.set_bc(qf::Scalar{0}, qf::Side::bottom, 0.5, 0.5, qf::dirichlet(0.0)),
               std::invalid_argument);
  qf::Tree periodic(qf::Domain{0, 0, 1.0, 1, 1, true, false}, {});
  auto s = periodic.add_scalar("s");
  EXPECT_THROW(periodic.set_bc(s, qf::Side::left, qf::dirichlet(0.0)), std::invalid_argument);
  EXPECT_NO_THROW(periodic.set_bc(s, qf::Side::top, qf::dirichlet(0.0)));
}

TEST(Tree, GeometryOfLevels) {
  qf::Tree t(qf::Domain{1.0, -2.0, 0.5, 3, 2}, {8, 9});
  EXPECT_EQ(t.blocks(), 6);
  EXPECT_EQ(t.level(0), 3);
  EXPECT_DOUBLE_EQ(t.h(0), 0.5 / 8);
  EXPECT_DOUBLE_EQ(t.x(0, 0), 1.0 + 0.5 * 0.5 / 8);
  refine_circle(t, 1.75, -1.5, 0.3, 2);
  double area = 0.0;
  for (const auto b : t.leaves()) area += 64 * t.h(b) * t.h(b);
  EXPECT_EQ(area, 1.5 * 1.0); // exact: sums of powers of two
}

TEST(Tree, RestrictionConservesTheIntegral) {
  qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 2, 1}, {8, 8});
  refine_circle(t, 1.0, 0.5, 0.35, 5);
  ASSERT_GE(t.topology().depth(), 4);
  auto s = t.add_scalar("s");
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  set_leaves(t, s, [&](double, double) { return u(rng); });
  std::vector<double> scratch;
  const double leaves = qf::integral(t, s, scratch);
  t.restrict_all(s);
  // every level's cover of the domain has the same integral
  for (int k = 0; k <= t.topology().depth(); ++k) {
    // the cover of level k: its blocks, plus the leaves coarser than k
    double sum = 0.0;
    for (std::int32_t b = 0; b < t.blocks(); ++b) {
      const int l = t.topology().key(b).level;
      if (l == k || (l < k && t.topology().is_leaf(b)))
        for (int j = 0; j < 8; ++j)
          for (int i = 0; i < 8; ++i) sum += t.at(s, b, i, j) * t.h(b) * t.h(b);
    }
    EXPECT_NEAR(sum, leaves, 1e-14 * static_cast<double>(t.leaf_cells())) << "level " << k;
  }
}

TEST_P(TreeBlock, BilinearProlongationIsSecondOrder) {
  // refine a uniform tree one level, the new cells prolonged; compare with the exact field
  const int B = GetParam();
  std::vector<double> errors;
  for (int level = 4; level <= 7; ++level) {
    qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 1, 1}, {B, level + 1});
    while (t.level(t.leaves()[0]) < level)
      t.adapt_cells([](std::int32_t, int, int) { return Decision::refine; });
    auto s = t.add_scalar("s");
    set_leaves(t, s, smooth);
    for (auto side : {qf::Side::left, qf::Side::right, qf::Side::bottom, qf::Side::top})
      t.set_bc(s, side, qf::dirichlet(smooth));
    t.adapt_cells([](std::int32_t, int, int) { return Decision::refine; });
    double err = 0.0;
    for (const auto b : t.leaves())
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i)
          err = std::max(err, std::abs(t.at(s, b, i, j) - smooth(t.x(b, i), t.y(b, j))));
    errors.push_back(err);
  }
  for (std::size_t n = 1; n < errors.size(); ++n)
    EXPECT_GT(errors[n - 1] / errors[n], 3.5)
        << "levels " << n + 3 << " -> " << n + 4 << ": " << errors[n - 1] << " -> " << errors[n];
}

TEST(Tree, InjectionRefineThenCoarsenIsExact) {
  qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 1, 1}, {8, 8});
  refine_circle(t, 0.5, 0.5, 0.3, 1);
  auto s = t.add_scalar("s", qf::intergrid_injection());
  set_leaves(t, s, smooth);
  const auto before = t.topology().keys().size();
  std::map<std::tuple<int, int, int, int, int>, double> values;
  for (const auto b : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) {
        const auto& k = t.topology().key(b);
        values[{k.level, k.x[0], k.x[1], i, j}] = t.at(s, b, i, j);
      }
  const auto st = t.adapt_cells([](std::int32_t, int, int) { return Decision::refine; });
  EXPECT_GT(st.refined, 0);
  t.adapt_cells([](std::int32_t, int, int) { return Decision::coarsen; });
  ASSERT_EQ(t.topology().keys().size(), before);
  for (const auto b : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) {
        const auto& k = t.topology().key(b);
        EXPECT_EQ(t.at(s, b, i, j), (values[{k.level, k.x[0], k.x[1], i, j}]));
      }
}

TEST_P(TreeBlock, EveryFaceOwnedOnceAndSynchronised) {
  const int B = GetParam();
  qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 2, 2, true, false}, {B, 8});
  refine_circle(t, 0.9, 1.1, 0.5, 4);
  const int depth = t.topology().depth();
  // faces in units of the finest cells
  const auto unit = [&](std::int32_t b) { return std::int64_t(1) << (depth - t.topology().key(b).level); };
  std::set<std::tuple<std::int64_t, std::int64_t, std::int64_t>> xfaces;
  for (const auto b : t.leaves()) {
    const auto o = t.owned_faces(b);
    const auto& k = t.topology().key(b);
    const auto w = unit(b);
    const auto width = std::int64_t(2 * B) << depth; // periodic x: faces at x and x + width agree
    for (int j = 0; j < B; ++j)
      for (int i = o.xbegin; i < o.xend; ++i) {
        const auto x = ((k.x[0] * B + i) * w) % width, y = (k.x[1] * B + j) * w;
        EXPECT_TRUE(xfaces.insert({x, y, w}).second) << "x-face seen twice";
      }
  }
  // for_each_face_x and for_each_face_y visit exactly the owned faces, on any thread count
  std::vector<int> visits_x(static_cast<std::size_t>(t.blocks()), 0), visits_y(visits_x);
  qf::for_each_face_x(t, [&](std::int32_t b, int, int) {
#pragma omp atomic
    ++visits_x[static_cast<std::size_t>(b)];
  });
  qf::for_each_face_y(t, [&](std::int32_t b, int, int) {
#pragma omp atomic
    ++visits_y[static_cast<std::size_t>(b)];
  });
  std::size_t total_x = 0;
  for (const auto b : t.leaves()) {
    const auto o = t.owned_faces(b);
    EXPECT_EQ(visits_x[static_cast<std::size_t>(b)], (o.xend - o.xbegin) * B);
    EXPECT_EQ(visits_y[static_cast<std::size_t>(b)], (o.yend - o.ybegin) * B);
    total_x += static_cast<std::size_t>(visits_x[static_cast<std::size_t>(b)]);
  }
  EXPECT_EQ(total_x, xfaces.size());
  // every leaf cell's west face is an owned face, or the two halves of it are
  for (const auto b : t.leaves()) {
    const auto& k = t.topology().key(b);
    const auto w = unit(b);
    const auto width = std::int64_t(2 * B) << depth;
    for (int j = 0; j < B; ++j) {
      const auto x = ((k.x[0] * B) * w) % width, y = (k.x[1] * B + j) * w;
      const bool whole = xfaces.count({x, y, w}) != 0;
      const bool halves = w > 1 && xfaces.count({x, y, w / 2}) && xfaces.count({x, y + w / 2, w / 2});
      EXPECT_TRUE(whole || halves);
    }
  }

  // a linear flux on the owned faces: after sync every copy, and every refined block's
  // faces, hold the exact face value
  auto f = t.add_face_vector("uf");
  auto ux = [](double x, double y) { return 0.5 + x - 2 * y; };
  auto uy = [](double x, double y) { return -1.0 + 3 * x + y; };
  for (const auto b : t.leaves()) {
    const auto o = t.owned_faces(b);
    const double h = t.h(b);
    for (int j = 0; j < B; ++j)
      for (int i = o.xbegin; i < o.xend; ++i)
        t.face_x(f, b)[i + j * (B + 1)] = ux(t.x(b, i) - 0.5 * h, t.y(b, j));
    for (int j = o.ybegin; j < o.yend; ++j)
      for (int i = 0; i < B; ++i) t.face_y(f, b)[i + j * B] = uy(t.x(b, i), t.y(b, j) - 0.5 * h);
  }
  t.sync_faces(f);
  double worst = 0.0;
  for (std::int32_t b = 0; b < t.blocks(); ++b) {
    const double h = t.h(b);
    for (int j = 0; j < B; ++j)
      for (int i = 0; i <= B; ++i) {
        double x = t.x(b, i) - 0.5 * h;
        if (x >= 2.0 - 1e-12) x -= 2.0; // the periodic copy at the east side
        worst = std::max(worst, std::abs(t.face_x(f, b)[i + j * (B + 1)] - ux(x, t.y(b, j))));
      }
    for (int j = 0; j <= B; ++j)
      for (int i = 0; i < B; ++i)
        worst = std::max(worst, std::abs(t.face_y(f, b)[i + j * B] - uy(t.x(b, i), t.y(b, j) - 0.5 * h)));
  }
  EXPECT_LT(worst, 1e-13);
}

TEST(Tree, ReductionsAreBitwiseTheSameOnOneAndTwoThreads) {
  qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 2, 1}, {8, 9});
  refine_circle(t, 1.0, 0.5, 0.3, 5);
  auto s = t.add_scalar("s");
  set_leaves(t, s, [](double x, double y) { return std::exp(x) * std::sin(40 * y) + 1e-9 * x; });
  std::vector<double> scratch;
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const double one = qf::integral(t, s, scratch);
  omp_set_num_threads(2);
  const double two = qf::integral(t, s, scratch);
  omp_set_num_threads(threads);
  EXPECT_EQ(std::memcmp(&one, &two, sizeof one), 0);

  // the ghost fill (parallel per level) too, and the adaptation it feeds
  auto copy = t.add_scalar("copy");
  t.data(copy) = t.data(s);
  for (auto side : {qf::Side::left, qf::Side::right, qf::Side::bottom, qf::Side::top}) {
    t.set_bc(s, side, qf::dirichlet(0.25));
    t.set_bc(copy, side, qf::dirichlet(0.25));
  }
  omp_set_num_threads(1);
  t.fill_ghosts(s);
  omp_set_num_threads(2);
  t.fill_ghosts(copy);
  refine_circle(t, 0.7, 0.4, 0.2, 1);
  omp_set_num_threads(threads);
  EXPECT_EQ(std::memcmp(t.data(s).data(), t.data(copy).data(), t.data(s).size() * sizeof(double)), 0);
}

TEST(Tree, FillGhostsReadsOnlyWhatItRestricts) {
  // Random adaptive trees with NaN in every refined block: fill_ghosts must give every leaf
  // ring the same bits as a fill after a full restriction, so it may read refined blocks
  // only where it restricted them first.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 12; ++trial) {
    const int B = trial % 2 == 0 ? 4 : 2; // at 2, rings as wide as the blocks
    qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 2, 1, trial % 3 == 0, trial % 4 == 0}, {B, 9});
    adapt_at_random(t, rng);
    ASSERT_GE(t.topology().depth(), 4);
    auto a = t.add_scalar("a");
    auto ref = t.add_scalar("ref");
    for (std::int32_t b = 0; b < t.blocks(); ++b)
      for (int j = -2; j < B + 2; ++j)
        for (int i = -2; i < B + 2; ++i) {
          const double v = u(rng);
          t.at(a, b, i, j) = t.topology().is_leaf(b) ? v : std::nan("");
          t.at(ref, b, i, j) = v;
        }
    set_walls(t, {a, ref}, qf::dirichlet(0.5));
    t.restrict_all(ref);
    t.fill_ghosts(ref);
    t.fill_ghosts(a);
    for (const auto b : t.leaves())
      for (int j = -2; j < B + 2; ++j)
        for (int i = -2; i < B + 2; ++i) {
          const double x = t.at(a, b, i, j), y = t.at(ref, b, i, j);
          ASSERT_EQ(std::memcmp(&x, &y, sizeof x), 0)
              << "trial " << trial << " block " << b << " cell " << i << "," << j << ": " << x << " vs " << y;
        }
  }
}

TEST(Tree, LevelPlanFillsTheLevelsRingsAsTheCutPlan) {
  // For every cut of random adaptive trees, with NaN in every block that is not a leaf of
  // the cut and in every ring: the level plan must give the rings of the cut's level-k
  // blocks the same bits as the whole cut's plan, so it may read only what it fills and
  // restricts itself, and it must leave the coarser leaves' rings alone.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int compared = 0;
  for (int trial = 0; trial < 8; ++trial) {
    const int B = trial % 2 == 0 ? 4 : 2;
    qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 2, 1, trial % 3 == 0, trial % 4 == 0}, {B, 9});
    adapt_at_random(t, rng);
    ASSERT_GE(t.topology().depth(), 4);
    auto a = t.add_scalar("a");
    auto ref = t.add_scalar("ref");
    set_walls(t, {a, ref}, qf::neumann(0.25));
    const auto& topo = t.topology();
    for (int k = 1; k <= topo.depth(); ++k) {
      const auto& cut = t.cut_plan(k);
      for (std::int32_t b = 0; b < t.blocks(); ++b)
        for (int j = -2; j < B + 2; ++j)
          for (int i = -2; i < B + 2; ++i) {
            const double v = u(rng);
            const bool interior = i >= 0 && i < B && j >= 0 && j < B;
            const bool cut_leaf = b < static_cast<std::int32_t>(cut.leaf.size()) && cut.leaf[b];
            t.at(a, b, i, j) = interior && cut_leaf ? v : std::nan("");
            t.at(ref, b, i, j) = v;
          }
      t.fill_ghosts(ref, cut, qf::Halo{2, true});
      t.fill_ghosts(a, t.level_plan(k), qf::Halo{2, true});
      for (const auto b : cut.leaves)
        for (int j = -2; j < B + 2; ++j)
          for (int i = -2; i < B + 2; ++i) {
            const double x = t.at(a, b, i, j), y = t.at(ref, b, i, j);
            const bool interior = i >= 0 && i < B && j >= 0 && j < B;
            if (b >= topo.level_begin(k) || interior) {
              ASSERT_EQ(std::memcmp(&x, &y, sizeof x), 0)
                  << "trial " << trial << " cut " << k << " block " << b << " cell " << i << "," << j << ": "
                  << x << " vs " << y;
              ++compared;
            } else
              ASSERT_TRUE(std::isnan(x)) << "a coarser leaf's ring was filled: cut " << k << " block " << b;
          }
    }
  }
  EXPECT_GT(compared, 10000);
}
