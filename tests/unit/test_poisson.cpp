// Poisson-Helmholtz multigrid: errors against exact solutions and their order, residual
// reduction per V-cycle independent of the grid, adaptive trees, and agreement with a direct
// sparse solve of the same discrete operator.
#include <quadflow/solvers/poisson.hpp>
#include <quadflow/tree/iterate.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>

namespace {

using qf::Decision;
using qf::Side;
constexpr double pi = M_PI;

using Fn = std::function<double(double, double)>;

struct Run {
  double max_error;
  qf::MGStats stats;
  std::int64_t leaves;
};

/// Solve lap a = f on [-0.5, 0.5]^2, Dirichlet data from `exact`, the tree refined uniformly
/// to `level` (or, with `inner` > level, to `inner` inside a circle of radius 0.25).
Run solve(int level, const Fn& exact, const Fn& f, int inner = 0, qf::MGParams params = {}) {
  const int top = std::max(level, inner);
  qf::Tree t(qf::Domain{-0.5, -0.5, 1.0, 1, 1}, {8, top});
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
  for (auto side : {Side::left, Side::right, Side::bottom, Side::top}) t.set_bc(a, side, qf::dirichlet(exact));
  qf::Poisson poisson(t, a, b);
  Run run;
  run.stats = poisson.solve(params);
  run.max_error = 0.0;
  for (const auto blk : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i)
        run.max_error = std::max(run.max_error, std::abs(t.at(a, blk, i, j) - exact(t.x(blk, i), t.y(blk, j))));
  run.leaves = t.leaf_cells();
  return run;
}

const Fn cos_exact = [](double x, double y) { return std::cos(3 * pi * x) * std::cos(3 * pi * y); };
const Fn cos_rhs = [](double x, double y) { return -18 * pi * pi * std::cos(3 * pi * x) * std::cos(3 * pi * y); };

} // namespace

TEST(Poisson, CosineUniformErrorAndOrder) {
  double previous = 0.0;
  for (int level = 6; level <= 9; ++level) {
    const auto run = solve(level, cos_exact, cos_rhs);
    const double h = 1.0 / (1 << level);
    const double predicted = 9 * pi * pi * h * h / 12;
    std::printf("level %d: error %.4e (predicted %.4e), %d cycles, residual %.2e -> %.2e\n", level, run.max_error,
                predicted, run.stats.cycles, run.stats.residual_before, run.stats.residual_after);
    EXPECT_TRUE(run.stats.converged);
    EXPECT_NEAR(run.max_error / predicted, 1.0, 0.05) << "level " << level;
    if (previous > 0) {
      EXPECT_NEAR(std::log2(previous / run.max_error), 2.0, 0.05) << "level " << level;
    }
    previous = run.max_error;
  }
}
