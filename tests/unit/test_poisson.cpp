// Poisson-Helmholtz multigrid: errors against exact solutions and their order, residual
// reduction per V-cycle independent of the grid, adaptive trees, and agreement with a direct
// sparse solve of the same discrete operator.
#include <quadflow/solvers/poisson.hpp>

#include <Eigen/SparseCore>
#include <Eigen/SparseLU>
#include <quadflow/tree/iterate.hpp>

#include "fixed_point.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <memory>
#include <vector>

namespace {

using qf::Decision;
using qf::Side;
constexpr double pi = M_PI;

using Fn = std::function<double(double, double)>;

struct Solved {
  double max_error;
  qf::MGStats stats;
  std::int64_t leaves;
  std::unique_ptr<qf::Tree> tree;
  qf::Scalar a;
};

/// Solve lap a = f on [-0.5, 0.5]^2, Dirichlet data from `exact`, the tree refined uniformly
/// to `level` (or, with `inner` > level, to `inner` inside a circle of radius 0.25).
using BCSetup = std::function<void(qf::Tree&, qf::Scalar)>;

Solved solve(int level, const Fn& exact, const Fn& f, int inner = 0, qf::MGParams params = {},
             const BCSetup& boundary = {}) {
  const int top = std::max(level, inner);
  auto owned = std::make_unique<qf::Tree>(qf::Domain{-0.5, -0.5, 1.0, 1, 1}, qf::TreeOptions{8, top});
  qf::Tree& t = *owned;
  for (;;) {
    const auto st = t.adapt_cells([&](std::int32_t b, int i, int j) {
      const int l = t.level(b);
      const bool in = std::hypot(t.x(b, i), t.y(b, j)) < 0.25;
      return l < level || (in && l < inner) ? Decision::refine : Decision::keep;
    });
    if (st.refined == 0) break;
  }
  auto a = t.add_scalar("a");
  auto b = t.add_scalar("b");
  for (const auto blk : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) t.at(b, blk, i, j) = f(t.x(blk, i), t.y(blk, j));
  for (auto side : {Side::left, Side::right, Side::bottom, Side::top})
    t.set_bc(a, side, qf::dirichlet(exact));
  if (boundary) boundary(t, a);
  qf::Poisson poisson(t, a, b);
  Solved run;
  run.stats = poisson.solve(params);
  run.max_error = 0.0;
  for (const auto blk : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i)
        run.max_error =
            std::max(run.max_error, std::abs(t.at(a, blk, i, j) - exact(t.x(blk, i), t.y(blk, j))));
  run.leaves = t.leaf_cells();
  run.a = a;
  run.tree = std::move(owned);
  return run;
}

const Fn cos_exact = [](double x, double y) { return std::cos(3 * pi * x) * std::cos(3 * pi * y); };
const Fn cos_rhs = [](double x, double y) {
  return -18 * pi * pi * std::cos(3 * pi * x) * std::cos(3 * pi * y);
};

} // namespace

TEST(Poisson, CosineUniformErrorAndOrder) {
  double previous = 0.0;
  for (int level = 6; level <= 9; ++level) {
    const auto run = solve(level, cos_exact, cos_rhs);
    const double h = 1.0 / (1 << level);
    const double predicted = 9 * pi * pi * h * h / 12;
    std::printf("level %d: error %.4e (predicted %.4e), %d cycles, residual %.2e -> %.2e\n", level,
                run.max_error, predicted, run.stats.cycles, run.stats.residual_before,
                run.stats.residual_after);
    EXPECT_TRUE(run.stats.converged);
    EXPECT_NEAR(run.max_error / predicted, 1.0, 0.05) << "level " << level;
    if (previous > 0) {
      EXPECT_NEAR(std::log2(previous / run.max_error), 2.0, 0.05) << "level " << level;
    }
    previous = run.max_error;
  }
}

TEST(Poisson, SineNonZeroBoundaryAndSegmentsAreSecondOrder) {
  const Fn exact = [](double x, double y) { return std::sin(3 * pi * x + 0.4) * std::sin(3 * pi * y + 0.7); };
  const Fn rhs = [&](double x, double y) { return -18 * pi * pi * exact(x, y); };
  // the bottom: Neumann (outward derivative -da/dy) except a Dirichlet segment whose edges
  // fall inside coarse cells; the other sides Dirichlet
  const BCSetup segment = [&](qf::Tree& t, qf::Scalar a) {
    t.set_bc(a, Side::bottom, qf::neumann([](double x, double y) {
               return -3 * pi * std::sin(3 * pi * x + 0.4) * std::cos(3 * pi * y + 0.7);
             }));
    t.set_bc(a, Side::bottom, -0.2 + 1e-3, 0.15 + 2e-3, qf::dirichlet(exact));
  };
  for (const bool with_segment : {false, true}) {
    double previous = 0.0;
    for (int level = 6; level <= 8; ++level) {
      const auto run = solve(level, exact, rhs, 0, {}, with_segment ? segment : BCSetup{});
      EXPECT_TRUE(run.stats.converged);
      if (previous > 0) {
        const double order = std::log2(previous / run.max_error);
        std::printf("%s level %d: error %.4e, order %.3f\n", with_segment ? "segment" : "dirichlet", level,
                    run.max_error, order);
        EXPECT_NEAR(order, 2.0, 0.1) << (with_segment ? "segment" : "dirichlet") << " level " << level;
      }
      previous = run.max_error;
    }
  }
}

TEST(Poisson, AdaptiveCircleIsSecondOrder) {
  // a circle two levels finer than the rest, all levels raised together
  double previous = 0.0;
  for (int level = 6; level <= 8; ++level) {
    const auto run = solve(level, cos_exact, cos_rhs, level + 2);
    std::printf("adaptive %d/%d: error %.4e, %d cycles, %lld leaves\n", level, level + 2, run.max_error,
                run.stats.cycles, static_cast<long long>(run.leaves));
    EXPECT_TRUE(run.stats.converged);
    EXPECT_LE(run.stats.cycles, 12);
    if (previous > 0) {
      EXPECT_GE(std::log2(previous / run.max_error), 1.8) << "level " << level;
    }
    previous = run.max_error;
  }
}

TEST(Poisson, CoarserLeavesRelaxedOncePerLevelGiveTheSameSolution) {
  // MGParams::coarser_leaf_relaxations = 1: at each level the leaves coarser than it take
  // one of the four relaxations only. On the adaptive circle (levels 6 and 8) the cycle
  // still reaches 1e-10 within 15 cycles, as with every relaxation, and the solution is the
  // every-relaxation one to 1e-10 of the solution's scale (its discretisation error is
  // 1.9e-3).
  qf::MGParams params;
  params.tolerance = 1e-10;
  const auto every = solve(6, cos_exact, cos_rhs, 8, params);
  params.coarser_leaf_relaxations = 1;
  const auto once = solve(6, cos_exact, cos_rhs, 8, params);
  std::printf("every relaxation: %d cycles, error %.6e; once a level: %d cycles, error %.6e\n",
              every.stats.cycles, every.max_error, once.stats.cycles, once.max_error);
  ASSERT_TRUE(every.stats.converged);
  ASSERT_TRUE(once.stats.converged);
  EXPECT_LE(once.stats.cycles, 15);
  double diff = 0.0;
  for (const auto blk : every.tree->leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i)
        diff =
            std::max(diff, std::abs(every.tree->at(every.a, blk, i, j) - once.tree->at(once.a, blk, i, j)));
  std::printf("largest difference %.2e\n", diff);
  EXPECT_LE(diff, 1e-10);
  EXPECT_GT(diff, 0.0) << "the option changed nothing in the cycle";
}

TEST(Poisson, RelaxationSolvesTheEquationsTheOperatorApplies) {
  // Blocks away from resolution jumps relax by rows gathered ahead (relax_interior_block),
  // apart from the equations apply() uses: a random correction whose residual is the
  // operator applied to it must not move (fixed_point.hpp). On a uniform tree (level 6),
  // where apply()'s flux form and the relaxation's equations are one operator (at
  // resolution jumps they differ by design, and such blocks keep the general sweep):
  // variable alpha, Helmholtz lambda, Dirichlet sides. Measured 4.4e-16; the west weight
  // made 1e-3 too large moved it by 4.6e-4.
  qf::Tree t(qf::Domain{-0.5, -0.5, 1.0, 1, 1}, qf::TreeOptions{8, 6});
  for (;;) {
    const auto st = t.adapt_cells(
        [&](std::int32_t b, int, int) { return t.level(b) < 6 ? Decision::refine : Decision::keep; });
    if (st.refined == 0) break;
  }
  auto a = t.add_scalar("a"), b = t.add_scalar("b"), lambda = t.add_scalar("lambda");
  auto alpha = t.add_face_vector("alpha");
  for (const auto blk : t.leaves()) {
    double* fx = t.face_x(alpha, blk);
    double* fy = t.face_y(alpha, blk);
    for (int k = 0; k < 8 * 9; ++k) fx[k] = fy[k] = 1.0 + 0.5 * std::sin(0.37 * k + blk);
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) t.at(lambda, blk, i, j) = -3.0;
  }
  t.sync_faces(alpha);
  for (auto side : {Side::left, Side::right, Side::bottom, Side::top}) t.set_bc(a, side, qf::dirichlet(0.0));
  qf::Poisson poisson(t, a, b, alpha, lambda);
  const double moved = relaxation_moves_its_fixed_point(poisson);
  std::printf("the fixed point moved by %.2e of its size\n", moved);
  EXPECT_LE(moved, 1e-12);
}

namespace {
/// The largest error of the leaf cells within two cells of a resolution jump (either side),
/// and the largest error of the uniform grid at `reference` level over the same place (its
/// cells within two cells of those): a max over a region, since the error changes sign.
void compare_near_jumps(int base, int inner, int reference) {
  const auto run = solve(base, cos_exact, cos_rhs, inner);
  const qf::Tree& t = *run.tree;
  // the uniform errors as images, indexed by cell
  struct Image {
    int n;
    std::vector<double> err;
  };
  auto image = [&](int level) {
    const auto u = solve(level, cos_exact, cos_rhs);
    Image im{1 << level, std::vector<double>(std::size_t(1) << (2 * level))};
    const qf::Tree& ut = *u.tree;
    for (const auto b : ut.leaves())
      for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 8; ++i) {
          const int ix = static_cast<int>((ut.x(b, i) + 0.5) * im.n),
                    iy = static_cast<int>((ut.y(b, j) + 0.5) * im.n);
          im.err[static_cast<std::size_t>(ix + iy * im.n)] =
              std::abs(ut.at(u.a, b, i, j) - cos_exact(ut.x(b, i), ut.y(b, j)));
        }
    return im;
  };
  const Image im = image(reference);
  double adaptive_max = 0.0, uniform_max = 0.0;
  int cells = 0;
  const auto& topo = t.topology();
  for (const auto b : t.leaves())
    for (int d : {qf::Tree::Topo::direction({-1, 0}), qf::Tree::Topo::direction({1, 0}),
                  qf::Tree::Topo::direction({0, -1}), qf::Tree::Topo::direction({0, 1})}) {
      const auto nb = topo.neighbour(b, d);
      const bool fine_side = nb == qf::Tree::Topo::missing;
      const bool coarse_side = nb >= 0 && !topo.is_leaf(nb);
      if (!fine_side && !coarse_side) continue;
      const auto o = qf::Tree::Topo::offset(d);
      for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 8; ++i) {
          const int from_side = o[0] < 0 ? i : o[0] > 0 ? 7 - i : o[1] < 0 ? j : 7 - j;
          if (from_side >= 2) continue;
          const double x = t.x(b, i), y = t.y(b, j);
          adaptive_max = std::max(adaptive_max, std::abs(t.at(run.a, b, i, j) - cos_exact(x, y)));
          ++cells;
          const int ix = static_cast<int>((x + 0.5) * im.n), iy = static_cast<int>((y + 0.5) * im.n);
          for (int q = -2; q <= 2; ++q)
            for (int p = -2; p <= 2; ++p) {
              const int u = ix + p, v = iy + q;
              if (u >= 0 && u < im.n && v >= 0 && v < im.n)
                uniform_max = std::max(uniform_max, im.err[static_cast<std::size_t>(u + v * im.n)]);
            }
        }
    }
  std::printf("levels %d..%d: %d cells near jumps, error %.4e; uniform level %d there %.4e; ratio %.3f\n",
              base, inner, cells, adaptive_max, reference, uniform_max, adaptive_max / uniform_max);
  EXPECT_GT(cells, 100);
  EXPECT_LE(adaptive_max, 1.2 * uniform_max);
}
} // namespace

TEST(Poisson, ErrorNextToJumpsWithinTheCoarseRegionsError) {
  // a circle two levels finer than a level-7 domain (jumps 7|8 and 8|9), and three levels
  // finer than a level-6 one (6|7, 7|8, 8|9): the elliptic error is global (the coarse
  // region sets it everywhere), and next to every jump it stays within 1.2 times the
  // uniform coarse grid's error there
  compare_near_jumps(7, 9, 7);
  compare_near_jumps(6, 9, 6);
}

TEST(Poisson, ResidualReductionIsGridIndependent) {
  // 1e-8 within 12 V(0, 4) cycles from 64^2 to 1024^2
  for (int level = 6; level <= 10; ++level) {
    const auto run = solve(level, cos_exact, cos_rhs);
    EXPECT_TRUE(run.stats.converged);
    EXPECT_LE(run.stats.cycles, 12) << "level " << level;
    EXPECT_LE(run.stats.residual_after, 1e-8 * run.stats.residual_before);
  }
}

TEST(Poisson, SameBitsOnOneAndTwoThreads) {
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const auto one = solve(6, cos_exact, cos_rhs, 8);
  omp_set_num_threads(2);
  const auto two = solve(6, cos_exact, cos_rhs, 8);
  omp_set_num_threads(threads);
  ASSERT_EQ(one.stats.cycles, two.stats.cycles);
  const auto& x = one.tree->data(one.a);
  const auto& y = two.tree->data(two.a);
  ASSERT_EQ(x.size(), y.size());
  EXPECT_EQ(std::memcmp(x.data(), y.data(), x.size() * sizeof(double)), 0);
}

TEST(Poisson, MatchesADirectSolveOfTheSameOperator) {
  // Small trees, uniform and adaptive: the operator A (and the boundary terms c) of
  // residual(a) = b - A a - c are probed column by column, A a = b - c is solved with Eigen's
  // sparse LU, and the multigrid solution must agree to 1e-10.
  for (const int inner : {0, 6}) {
    qf::Tree t(qf::Domain{-0.5, -0.5, 1.0, 2, 1}, {4, 6});
    for (;;) {
      const auto st = t.adapt_cells([&](std::int32_t b, int i, int j) {
        const int l = t.level(b);
        const bool in = std::hypot(t.x(b, i) - 0.4, t.y(b, j) - 0.1) < 0.2;
        return l < 4 || (in && l < inner) ? Decision::refine : Decision::keep;
      });
      if (st.refined == 0) break;
    }
    auto a = t.add_scalar("a");
    auto b = t.add_scalar("b");
    auto lambda = t.add_scalar("lambda");
    for (const auto blk : t.leaves())
      for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 4; ++i) {
          t.at(b, blk, i, j) = std::sin(4 * t.x(blk, i)) + t.y(blk, j);
          t.at(lambda, blk, i, j) = -1.0 - t.x(blk, i) * t.x(blk, i);
        }
    t.set_bc(a, Side::left, qf::dirichlet([](double, double y) { return y; }));
    t.set_bc(a, Side::bottom, qf::neumann(0.5));
    t.set_bc(a, Side::bottom, 0.1, 0.6, qf::dirichlet(1.0));
    qf::Poisson poisson(t, a, b, {}, lambda);

    std::vector<std::pair<std::int32_t, int>> cells; // (block, i + 4 j)
    for (const auto blk : t.leaves())
      for (int c = 0; c < 16; ++c) cells.push_back({blk, c});
    const auto n = static_cast<Eigen::Index>(cells.size());
    ASSERT_LT(n, 4000);
    auto set = [&](const Eigen::VectorXd& v) {
      for (Eigen::Index k = 0; k < n; ++k)
        t.at(a, cells[k].first, cells[k].second % 4, cells[k].second / 4) = v[k];
    };
    auto residual = [&] {
      poisson.residual();
      Eigen::VectorXd r(n);
      for (Eigen::Index k = 0; k < n; ++k)
        r[k] = t.at(poisson.residual_field(), cells[k].first, cells[k].second % 4, cells[k].second / 4);
      return r;
    };
    set(Eigen::VectorXd::Zero(n));
    const Eigen::VectorXd r0 = residual(); // b - c
    std::vector<Eigen::Triplet<double>> entries;
    for (Eigen::Index k = 0; k < n; ++k) {
      Eigen::VectorXd unit = Eigen::VectorXd::Zero(n);
      unit[k] = 1.0;
      set(unit);
      const Eigen::VectorXd column = r0 - residual();
      for (Eigen::Index m = 0; m < n; ++m)
        if (column[m] != 0.0) entries.emplace_back(m, k, column[m]);
    }
    Eigen::SparseMatrix<double> A(n, n);
    A.setFromTriplets(entries.begin(), entries.end());
    Eigen::SparseLU<Eigen::SparseMatrix<double>> lu(A);
    ASSERT_EQ(lu.info(), Eigen::Success);
    const Eigen::VectorXd direct = lu.solve(r0);

    set(Eigen::VectorXd::Zero(n));
    qf::MGParams params;
    params.tolerance = 1e-14;
    params.max_cycles = 40;
    const auto st = poisson.solve(params);
    double worst = 0.0, scale = direct.cwiseAbs().maxCoeff();
    for (Eigen::Index k = 0; k < n; ++k)
      worst = std::max(
          worst, std::abs(t.at(a, cells[k].first, cells[k].second % 4, cells[k].second / 4) - direct[k]));
    std::printf("%s: %lld cells, %d cycles, |multigrid - direct| = %.3e (solution scale %.3f)\n",
                inner ? "adaptive" : "uniform", static_cast<long long>(n), st.cycles, worst, scale);
    EXPECT_LT(worst, 1e-10 * std::max(1.0, scale));
  }
}

TEST(Poisson, PureNeumannWithACompatibleRightHandSideConverges) {
  // a = cos(2 pi x) cos(2 pi y): zero normal derivative on every side, zero mean
  const Fn exact = [](double x, double y) { return std::cos(2 * pi * x) * std::cos(2 * pi * y); };
  for (const bool periodic : {false, true}) {
    double previous = 0.0;
    for (int level = 6; level <= 7; ++level) {
      qf::Tree t(qf::Domain{-0.5, -0.5, 1.0, 1, 1, periodic, periodic}, {8, level + 1});
      for (;;) {
        const auto st = t.adapt_cells([&](std::int32_t b, int i, int j) {
          const bool in = std::hypot(t.x(b, i) - 0.1, t.y(b, j)) < 0.2;
          return t.level(b) < level || (in && t.level(b) <= level) ? Decision::refine : Decision::keep;
        });
        if (st.refined == 0) break;
      }
      auto a = t.add_scalar("a");
      auto b = t.add_scalar("b");
      for (const auto blk : t.leaves())
        for (int j = 0; j < 8; ++j)
          for (int i = 0; i < 8; ++i) t.at(b, blk, i, j) = -8 * pi * pi * exact(t.x(blk, i), t.y(blk, j));
      // make it compatible discretely: zero integral
      std::vector<double> scratch;
      const double mean = qf::integral(t, b, scratch);
      for (const auto blk : t.leaves())
        for (int j = 0; j < 8; ++j)
          for (int i = 0; i < 8; ++i) t.at(b, blk, i, j) -= mean;
      qf::Poisson poisson(t, a, b); // the default conditions: homogeneous Neumann
      const auto st = poisson.solve();
      EXPECT_TRUE(st.converged) << "periodic " << periodic;
      EXPECT_LE(st.cycles, 12);
      EXPECT_NEAR(qf::integral(t, a, scratch), 0.0, 1e-12);
      double err = 0.0;
      for (const auto blk : t.leaves())
        for (int j = 0; j < 8; ++j)
          for (int i = 0; i < 8; ++i)
            err = std::max(err, std::abs(t.at(a, blk, i, j) - exact(t.x(blk, i), t.y(blk, j))));
      std::printf("%s level %d: %d cycles, error %.3e\n", periodic ? "periodic" : "neumann", level, st.cycles,
                  err);
      if (previous > 0) {
        EXPECT_GT(std::log2(previous / err), 1.8);
      }
      previous = err;
    }
  }
}

TEST(Poisson, HighContrastInclusionConvergesWithBiCGStab) {
  // div(alpha grad a) = exp(-20 r^2), alpha = 1 outside and 1 / contrast inside a circle of
  // radius 0.2 (alpha = 1/rho for a heavy inclusion), harmonic means on faces, on a tree two
  // levels finer along the circle. BiCGStab with one V(0, 4) cycle as preconditioner, on
  // rediscretised or Galerkin coarse levels: 1e-8 within 12 iterations for contrasts 1e3 and
  // 1e6 (measured 8 and 10, and 8 and 9; plain V-cycles need 21 and 26).
  for (const double contrast : {1e3, 1e6}) {
    qf::Tree t(qf::Domain{-0.5, -0.5, 1.0, 1, 1}, {8, 9});
    for (;;) {
      const auto st = t.adapt_cells([&](std::int32_t b, int i, int j) {
        const double d = std::abs(std::hypot(t.x(b, i), t.y(b, j)) - 0.2);
        return t.level(b) < 7 || (d < 0.05 && t.level(b) < 9) ? Decision::refine : Decision::keep;
      });
      if (st.refined == 0) break;
    }
    auto a = t.add_scalar("a");
    auto b = t.add_scalar("b");
    auto alpha = t.add_face_vector("alpha");
    const auto coefficient = [&](double x, double y) {
      return std::hypot(x, y) < 0.2 ? 1.0 / contrast : 1.0;
    };
    const auto harmonic = [](double p, double q) { return 2.0 * p * q / (p + q); };
    for (const auto blk : t.leaves()) {
      const double h = t.h(blk);
      for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 8; ++i) {
          const double x = t.x(blk, i), y = t.y(blk, j);
          t.at(b, blk, i, j) = std::exp(-20 * (x * x + y * y));
        }
      for (int j = 0; j < 8; ++j)
        for (int i = 0; i <= 8; ++i) {
          const double x = t.x(blk, i) - 0.5 * h, y = t.y(blk, j);
          t.face_x(alpha, blk)[i + j * 9] =
              harmonic(coefficient(x - 0.5 * h, y), coefficient(x + 0.5 * h, y));
        }
      for (int j = 0; j <= 8; ++j)
        for (int i = 0; i < 8; ++i) {
          const double x = t.x(blk, i), y = t.y(blk, j) - 0.5 * h;
          t.face_y(alpha, blk)[i + j * 8] =
              harmonic(coefficient(x, y - 0.5 * h), coefficient(x, y + 0.5 * h));
        }
    }
    for (auto side : {Side::left, Side::right, Side::bottom, Side::top})
      t.set_bc(a, side, qf::dirichlet(0.0));
    qf::Poisson poisson(t, a, b, alpha);
    for (const bool galerkin : {false, true}) {
      std::fill(t.data(a).begin(), t.data(a).end(), 0.0);
      qf::MGParams params;
      params.max_cycles = 30;
      params.galerkin = galerkin;
      const auto st = poisson.solve_bicgstab(params);
      std::printf("contrast %.0e, %s coarse levels: %d iterations (%d V-cycles), residual %.2e -> %.2e\n",
                  contrast, galerkin ? "Galerkin" : "rediscretised", st.iterations, st.cycles,
                  st.residual_before, st.residual_after);
      EXPECT_TRUE(st.converged);
      EXPECT_LE(st.iterations, 12);
      EXPECT_LE(st.residual_after, 1e-8 * st.residual_before);
    }
  }
}

TEST(Poisson, ConjugateGradientInTheSymmetricCase) {
  // a uniform tree and Dirichlet sides: the operator is symmetric and definite, and CG
  // preconditioned by the symmetric Galerkin V(2, 2) cycle gives the multigrid's solution in
  // 6 iterations at 64^2 to 512^2 (the discretisation error, (3 pi)^2 h^2 / 12, unchanged)
  for (int level = 6; level <= 9; ++level) {
    auto owned = std::make_unique<qf::Tree>(qf::Domain{-0.5, -0.5, 1.0, 1, 1}, qf::TreeOptions{8, level});
    qf::Tree& t = *owned;
    for (;;) {
      const auto st = t.adapt_cells(
          [&](std::int32_t b, int, int) { return t.level(b) < level ? Decision::refine : Decision::keep; });
      if (st.refined == 0) break;
    }
    auto a = t.add_scalar("a");
    auto b = t.add_scalar("b");
    for (const auto blk : t.leaves())
      for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 8; ++i) t.at(b, blk, i, j) = cos_rhs(t.x(blk, i), t.y(blk, j));
    for (auto side : {Side::left, Side::right, Side::bottom, Side::top})
      t.set_bc(a, side, qf::dirichlet(cos_exact));
    qf::Poisson poisson(t, a, b);
    const auto st = poisson.solve_cg();
    double error = 0.0;
    for (const auto blk : t.leaves())
      for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 8; ++i)
          error = std::max(error, std::abs(t.at(a, blk, i, j) - cos_exact(t.x(blk, i), t.y(blk, j))));
    const double h = 1.0 / (1 << level);
    std::printf("level %d: %d CG iterations, error / predicted %.4f\n", level, st.iterations,
                error / (9 * pi * pi * h * h / 12));
    EXPECT_TRUE(st.converged);
    EXPECT_LE(st.iterations, 8);
    EXPECT_NEAR(error / (9 * pi * pi * h * h / 12), 1.0, 0.05);
  }
}

TEST(Poisson, OneSolverFollowsAdaptations) {
  // a solver made once, the tree refined around a circle in two steps with refresh() after
  // each: the same bits as a solver made for the final tree, and no field added by refresh
  auto solve_on = [](bool reuse) {
    auto owned = std::make_unique<qf::Tree>(qf::Domain{-0.5, -0.5, 1.0, 1, 1}, qf::TreeOptions{8, 8});
    qf::Tree& t = *owned;
    for (;;) {
      const auto st = t.adapt_cells(
          [&](std::int32_t b, int, int) { return t.level(b) < 6 ? Decision::refine : Decision::keep; });
      if (st.refined == 0) break;
    }
    auto a = t.add_scalar("a");
    auto b = t.add_scalar("b");
    for (auto side : {Side::left, Side::right, Side::bottom, Side::top})
      t.set_bc(a, side, qf::dirichlet(cos_exact));
    auto set_rhs = [&] {
      for (const auto blk : t.leaves())
        for (int j = 0; j < 8; ++j)
          for (int i = 0; i < 8; ++i) t.at(b, blk, i, j) = cos_rhs(t.x(blk, i), t.y(blk, j));
    };
    set_rhs();
    std::unique_ptr<qf::Poisson> poisson;
    if (reuse) {
      poisson = std::make_unique<qf::Poisson>(t, a, b);
      poisson->solve();
    }
    const int fields = t.scalar_count();
    for (int level = 7; level <= 8; ++level) {
      t.adapt_cells([&](std::int32_t blk, int i, int j) {
        return std::hypot(t.x(blk, i), t.y(blk, j)) < 0.25 && t.level(blk) < level ? Decision::refine
                                                                                   : Decision::keep;
      });
      set_rhs();
      if (reuse) poisson->refresh();
    }
    if (!reuse) poisson = std::make_unique<qf::Poisson>(t, a, b);
    std::fill(t.data(a).begin(), t.data(a).end(), 0.0);
    const auto st = poisson->solve();
    EXPECT_TRUE(st.converged);
    if (reuse) {
      EXPECT_EQ(t.scalar_count(), fields);
    }
    std::vector<double> leaves;
    for (const auto blk : t.leaves())
      for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 8; ++i) leaves.push_back(t.at(a, blk, i, j));
    return leaves;
  };
  const auto once = solve_on(true), fresh = solve_on(false);
  ASSERT_EQ(once.size(), fresh.size());
  EXPECT_EQ(std::memcmp(once.data(), fresh.data(), once.size() * sizeof(double)), 0);
}

TEST(Poisson, HelmholtzOnAnAdaptiveTreeIsSecondOrder) {
  // div(grad a) + lambda a = b with lambda = -1/dt (an implicit diffusion step), lambda
  // varying in space, a = exp(x) sin(2 y) + x y, Dirichlet on three sides and Neumann on one
  const Fn exact = [](double x, double y) { return std::exp(x) * std::sin(2 * y) + x * y; };
  const auto lambda_of = [](double x, double y) { return -50.0 * (1.0 + x * x + 0.5 * y); };
  double previous = 0.0;
  for (int level = 5; level <= 7; ++level) {
    qf::Tree t(qf::Domain{-0.5, -0.5, 1.0, 1, 1}, {8, level + 2});
    for (;;) {
      const auto st = t.adapt_cells([&](std::int32_t b, int i, int j) {
        const bool band = std::abs(t.x(b, i) - 0.6 * t.y(b, j)) < 0.1;
        return t.level(b) < level || (band && t.level(b) < level + 2) ? Decision::refine : Decision::keep;
      });
      if (st.refined == 0) break;
    }
    auto a = t.add_scalar("a");
    auto b = t.add_scalar("b");
    auto lambda = t.add_scalar("lambda");
    for (const auto blk : t.leaves())
      for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 8; ++i) {
          const double x = t.x(blk, i), y = t.y(blk, j);
          const double lap = -3.0 * std::exp(x) * std::sin(2 * y); // (1 - 4) exp(x) sin(2y)
          t.at(lambda, blk, i, j) = lambda_of(x, y);
          t.at(b, blk, i, j) = lap + lambda_of(x, y) * exact(x, y);
        }
    for (auto side : {Side::left, Side::bottom, Side::top}) t.set_bc(a, side, qf::dirichlet(exact));
    t.set_bc(a, Side::right,
             qf::neumann([](double, double y) { return std::exp(0.5) * std::sin(2 * y) + y; }));
    qf::Poisson poisson(t, a, b, {}, lambda);
    const auto st = poisson.solve();
    EXPECT_TRUE(st.converged);
    EXPECT_LE(st.cycles, 12);
    double err = 0.0;
    for (const auto blk : t.leaves())
      for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 8; ++i)
          err = std::max(err, std::abs(t.at(a, blk, i, j) - exact(t.x(blk, i), t.y(blk, j))));
    if (previous > 0) {
      const double order = std::log2(previous / err);
      std::printf("helmholtz level %d/%d: error %.3e, order %.3f, %d cycles\n", level, level + 2, err, order,
                  st.cycles);
      EXPECT_GE(order, 1.8);
    }
    previous = err;
  }
}
