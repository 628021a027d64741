// The implicit viscous operator div(2 eta D(u)) + lambda u = b on the multigrid cycle:
// second order against a manufactured solution with variable viscosity, on uniform and
// adaptive trees, grid-independent convergence of the coupled relaxation, and the same bits
// on 1 and 2 threads.
#include <quadflow/solvers/viscosity.hpp>
#include <quadflow/tree/iterate.hpp>

#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <memory>

namespace {

using qf::Decision;
using qf::Side;
using Fn = std::function<double(double, double)>;

// the manufactured problem
double U(double x, double y) { return std::sin(2 * x) * std::cos(y) + x * y; }
double V(double x, double y) { return std::cos(x) * y * y - 0.5 * x; }
double eta(double x, double y) { return 1.0 + 0.5 * std::sin(x + 2 * y); }
constexpr double lambda = -3.0;

/// central differences of the continuous fields (error ~1e-8, far below the scheme's)
constexpr double d = 1e-4;
double dx(const Fn& f, double x, double y) { return (f(x + d, y) - f(x - d, y)) / (2 * d); }
double dy(const Fn& f, double x, double y) { return (f(x, y + d) - f(x, y - d)) / (2 * d); }

double rhs_u(double x, double y) {
  const Fn sxx = [](double p, double q) { return 2 * eta(p, q) * dx(U, p, q); };
  const Fn sxy = [](double p, double q) { return eta(p, q) * (dy(U, p, q) + dx(V, p, q)); };
  return dx(sxx, x, y) + dy(sxy, x, y) + lambda * U(x, y);
}
double rhs_v(double x, double y) {
  const Fn sxy = [](double p, double q) { return eta(p, q) * (dy(U, p, q) + dx(V, p, q)); };
  const Fn syy = [](double p, double q) { return 2 * eta(p, q) * dy(V, p, q); };
  return dx(sxy, x, y) + dy(syy, x, y) + lambda * V(x, y);
}

struct Solved {
  double error;
  qf::MGStats stats;
  std::unique_ptr<qf::Tree> tree;
  qf::Vector u;
};

Solved solve(int level, int inner) {
  auto owned = std::make_unique<qf::Tree>(qf::Domain{-0.5, -0.5, 1.0, 1, 1},
                                          qf::TreeOptions{8, std::max(level, inner)});
  qf::Tree& t = *owned;
  for (;;) {
    const auto st = t.adapt_cells([&](std::int32_t b, int i, int j) {
      const bool band = std::abs(t.x(b, i) + 0.4 * t.y(b, j) - 0.1) < 0.1;
      return t.level(b) < level || (band && t.level(b) < inner) ? Decision::refine : Decision::keep;
    });
    if (st.refined == 0) break;
  }
  auto u = t.add_vector("u");
  auto b = t.add_vector("b");
  auto lam = t.add_scalar("lambda");
  auto e = t.add_scalar("eta");
  for (const auto blk : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) {
        const double x = t.x(blk, i), y = t.y(blk, j);
        t.at(b.x, blk, i, j) = rhs_u(x, y);
        t.at(b.y, blk, i, j) = rhs_v(x, y);
        t.at(lam, blk, i, j) = lambda;
        t.at(e, blk, i, j) = eta(x, y);
      }
  for (auto side : {Side::left, Side::right, Side::bottom, Side::top}) t.set_bc(e, side, qf::dirichlet(eta));
  for (auto side : {Side::left, Side::right, Side::bottom, Side::top}) {
    t.set_bc(u.x, side, qf::dirichlet(U));
    t.set_bc(u.y, side, qf::dirichlet(V));
  }
  qf::Viscosity viscosity(t, u, b, e, lam);
  Solved s;
  s.stats = viscosity.solve();
  s.error = 0.0;
  for (const auto blk : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) {
        const double x = t.x(blk, i), y = t.y(blk, j);
        s.error = std::max(
            {s.error, std::abs(t.at(u.x, blk, i, j) - U(x, y)), std::abs(t.at(u.y, blk, i, j) - V(x, y))});
      }
  s.u = u;
  s.tree = std::move(owned);
  return s;
}

} // namespace

TEST(Viscosity, UniformIsSecondOrderWithGridIndependentCycles) {
  double previous = 0.0;
  for (int level = 5; level <= 8; ++level) {
    const auto s = solve(level, 0);
    std::printf("uniform %d: error %.4e, %d cycles, residual %.2e -> %.2e\n", level, s.error, s.stats.cycles,
                s.stats.residual_before, s.stats.residual_after);
    EXPECT_TRUE(s.stats.converged);
    EXPECT_LE(s.stats.cycles, 12);
    if (previous > 0) {
      EXPECT_NEAR(std::log2(previous / s.error), 2.0, 0.1) << "level " << level;
    }
    previous = s.error;
  }
}

TEST(Viscosity, AdaptiveBandIsSecondOrder) {
  double previous = 0.0;
  for (int level = 5; level <= 7; ++level) {
    const auto s = solve(level, level + 2);
    std::printf("adaptive %d/%d: error %.4e, %d cycles\n", level, level + 2, s.error, s.stats.cycles);
    EXPECT_TRUE(s.stats.converged);
    EXPECT_LE(s.stats.cycles, 12);
    if (previous > 0) {
      EXPECT_GE(std::log2(previous / s.error), 1.8) << "level " << level;
    }
    previous = s.error;
  }
}

TEST(Viscosity, SameBitsOnOneAndTwoThreads) {
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const auto one = solve(5, 7);
  omp_set_num_threads(2);
  const auto two = solve(5, 7);
  omp_set_num_threads(threads);
  for (const auto comp : {&qf::Vector::x, &qf::Vector::y}) {
    const auto& p = one.tree->data(one.u.*comp);
    const auto& q = two.tree->data(two.u.*comp);
    ASSERT_EQ(p.size(), q.size());
    EXPECT_EQ(std::memcmp(p.data(), q.data(), p.size() * sizeof(double)), 0);
  }
}

TEST(Viscosity, ViscosityJumpConvergesWithBiCGStab) {
  // eta = 100 inside a circle of radius 0.2, 1 outside, lambda = -100, on a tree two levels
  // finer along the circle: the plain cycle does not reach 1e-8 in 60 cycles, BiCGStab with
  // one cycle as preconditioner does (12 iterations when measured). Contrasts of 1e6 do not
  // converge yet (the open part of the viscous solve).
  qf::Tree t(qf::Domain{-0.5, -0.5, 1.0, 1, 1}, {8, 8});
  for (;;) {
    const auto st = t.adapt_cells([&](std::int32_t b, int i, int j) {
      const double dist = std::abs(std::hypot(t.x(b, i), t.y(b, j)) - 0.2);
      return t.level(b) < 6 || (dist < 0.05 && t.level(b) < 8) ? Decision::refine : Decision::keep;
    });
    if (st.refined == 0) break;
  }
  auto u = t.add_vector("u");
  auto b = t.add_vector("b");
  auto e = t.add_scalar("eta");
  auto lam = t.add_scalar("lambda");
  for (const auto blk : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) {
        const double x = t.x(blk, i), y = t.y(blk, j);
        t.at(b.x, blk, i, j) = std::exp(-20 * (x * x + y * y));
        t.at(b.y, blk, i, j) = x;
        t.at(e, blk, i, j) = std::hypot(x, y) < 0.2 ? 100.0 : 1.0;
        t.at(lam, blk, i, j) = -100.0;
      }
  for (auto side : {Side::left, Side::right, Side::bottom, Side::top}) {
    t.set_bc(u.x, side, qf::dirichlet(0.0));
    t.set_bc(u.y, side, qf::dirichlet(0.0));
  }
  qf::Viscosity viscosity(t, u, b, e, lam);
  qf::MGParams params;
  params.max_cycles = 20;
  const auto st = viscosity.solve_bicgstab(params);
  std::printf("eta jump 1e2: %d iterations (%d cycles), residual %.2e -> %.2e\n", st.iterations, st.cycles,
              st.residual_before, st.residual_after);
  EXPECT_TRUE(st.converged);
  EXPECT_LE(st.residual_after, 1e-8 * st.residual_before);
}
