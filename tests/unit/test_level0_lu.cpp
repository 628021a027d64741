// The level-0 factorisation (solvers/level0_lu.hpp) against a dense LU with partial pivoting
// of the same matrix: the band path on a narrow band, with and without the row exchanges
// it exists for; the sparse path on a band too wide (a periodic side across the rows); a
// singular band refused. Each solves A x = A x* for a random x*, to round-off in the
// condition number.
#include <quadflow/solvers/level0_lu.hpp>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <cstdio>
#include <random>
#include <vector>

namespace {

using Entry = qf::LevelZeroLU::Entry;

/// the entries as a dense matrix (repeated positions summed)
Eigen::MatrixXd dense(std::int64_t n, const std::vector<Entry>& entries) {
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  for (const auto& e : entries) a(e.row, e.column) += e.value;
  return a;
}

/// max |x - x*| / max |x*| after solving A x = A x* with the factorisation, and the same for
/// Eigen's dense partial-pivoting LU (the reference for what round-off leaves)
std::pair<double, double> solve_errors(qf::LevelZeroLU& lu, std::int64_t n,
                                       const std::vector<Entry>& entries) {
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd exact(n);
  for (std::int64_t k = 0; k < n; ++k) exact[k] = u(gen);
  const Eigen::MatrixXd a = dense(n, entries);
  const Eigen::VectorXd b = a * exact;
  std::vector<double> x(b.data(), b.data() + n);
  lu.solve(x.data());
  double error = 0.0;
  for (std::int64_t k = 0; k < n; ++k) error = std::max(error, std::abs(x[std::size_t(k)] - exact[k]));
  const Eigen::VectorXd reference = a.partialPivLu().solve(b);
  return {error / exact.cwiseAbs().maxCoeff(),
          (reference - exact).cwiseAbs().maxCoeff() / exact.cwiseAbs().maxCoeff()};
}

/// The 5-point Laplacian with Dirichlet sides on an nx x ny grid, numbered row by row, with
/// C components coupled by `cross` at each cell; `periodic_y` joins the last row to the first.
std::vector<Entry> laplacian(int nx, int ny, int C, double cross, bool periodic_y) {
  std::vector<Entry> e;
  const auto id = [&](int i, int j, int m) { return std::int64_t(C) * (i + std::int64_t(j) * nx) + m; };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      for (int m = 0; m < C; ++m) {
        e.push_back({id(i, j, m), id(i, j, m), -4.0});
        if (i > 0) e.push_back({id(i, j, m), id(i - 1, j, m), 1.0});
        if (i + 1 < nx) e.push_back({id(i, j, m), id(i + 1, j, m), 1.0});
        if (j > 0 || periodic_y) e.push_back({id(i, j, m), id(i, (j + ny - 1) % ny, m), 1.0});
        if (j + 1 < ny || periodic_y) e.push_back({id(i, j, m), id(i, (j + 1) % ny, m), 1.0});
        if (C == 2) e.push_back({id(i, j, m), id(i, j, 1 - m), cross});
      }
  return e;
}

TEST(LevelZeroLU, BandOfThePressuresRootGridSolvesToRoundOff) {
  // the silo's root grid: 16 x 24 cells, 17 diagonals each side
  const auto entries = laplacian(16, 24, 1, 0.0, false);
  qf::LevelZeroLU lu;
  ASSERT_TRUE(lu.factorize(384, entries));
  EXPECT_TRUE(lu.banded());
  const auto [error, reference] = solve_errors(lu, 384, entries);
  std::printf("band, 384 unknowns: error %.2e, dense LU's %.2e\n", error, reference);
  EXPECT_LT(error, 1e-12);
}

TEST(LevelZeroLU, RowExchangesSolveABandWithZeroDiagonal) {
  // two components coupled only across: each cell's diagonal 2 x 2 block is [0 1; 1 0] plus
  // a weak Laplacian, so the first pivot of every cell is zero without an exchange
  auto entries = laplacian(8, 6, 2, 1.0, false);
  for (auto& e : entries)
    if (e.row == e.column)
      e.value = 0.0;
    else if (e.row / 2 != e.column / 2)
      e.value *= 0.1;
  qf::LevelZeroLU lu;
  ASSERT_TRUE(lu.factorize(96, entries));
  EXPECT_TRUE(lu.banded());
  const auto [error, reference] = solve_errors(lu, 96, entries);
  std::printf("band with exchanges, 96 unknowns: error %.2e, dense LU's %.2e\n", error, reference);
  EXPECT_LT(error, 100.0 * std::max(reference, 1e-15));
  EXPECT_LT(error, 1e-11);
}

TEST(LevelZeroLU, RandomNonsymmetricBandMatchesTheDenseLU) {
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const std::int64_t n = 200, kl = 7, ku = 4;
  std::vector<Entry> entries;
  for (std::int64_t i = 0; i < n; ++i)
    for (std::int64_t j = std::max<std::int64_t>(0, i - kl); j <= std::min(n - 1, i + ku); ++j)
      entries.push_back({i, j, u(gen)});
  qf::LevelZeroLU lu;
  ASSERT_TRUE(lu.factorize(n, entries));
  EXPECT_TRUE(lu.banded());
  const auto [error, reference] = solve_errors(lu, n, entries);
  std::printf("random band, kl 7, ku 4: error %.2e, dense LU's %.2e\n", error, reference);
  EXPECT_LT(error, 100.0 * std::max(reference, 1e-15));
}

TEST(LevelZeroLU, PeriodicAcrossTheRowsGoesToTheSparseLU) {
  // 16 x 24 periodic in y: the first row of cells couples with the last, 368 apart; a shift
  // keeps the periodic Laplacian regular
  auto entries = laplacian(16, 24, 1, 0.0, true);
  for (auto& e : entries)
    if (e.row == e.column) e.value -= 0.5;
  qf::LevelZeroLU lu;
  ASSERT_TRUE(lu.factorize(384, entries));
  EXPECT_FALSE(lu.banded());
  const auto [error, reference] = solve_errors(lu, 384, entries);
  std::printf("sparse, periodic: error %.2e, dense LU's %.2e\n", error, reference);
  EXPECT_LT(error, 1e-12);
}

TEST(LevelZeroLU, SingularBandIsRefused) {
  auto entries = laplacian(6, 5, 1, 0.0, false);
  for (auto& e : entries)
    if (e.column == 11) e.value = 0.0; // a zero column
  qf::LevelZeroLU lu;
  EXPECT_FALSE(lu.factorize(30, entries));
}

} // namespace
