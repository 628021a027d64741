// The factorisation of the coarsest level's matrix, which the exact level-0 solves share
// (solvers/coarse.hpp, solvers/galerkin.hpp).
//
// The root grid's unknowns are numbered row by row, C (gx + gy nx) + m, so a stencil of
// radius R couples unknowns at most C (R nx + R) + C - 1 apart: the matrix is a band a few
// rows of cells wide (the silo's root grid is 16 cells wide: 16 diagonals on each side for
// the pressure's five-point stencil, 69 for the Galerkin viscous operator of radius 2 and 2
// components).
//   Such a band is factorised by LU with partial pivoting in band storage (LAPACK's dgbtf2
// layout: the band by columns, with kl more diagonals above it for the fill the row
// exchanges bring): n kl (kl + ku) multiply-adds, contiguous in each column. A matrix whose
// band is wide (a side periodic across the rows couples the first row of cells with the
// last; a bordered mean constraint is a dense row) goes to Eigen's sparse LU (COLAMD
// ordering) instead, whose symbolic analysis is kept while the pattern does not change.
// Why not the sparse LU always: the pressure's level 0 is factorised again at every step
// (the density moves), and for a few hundred unknowns the supernodal method's overhead is
// most of its time. Measured on the silo's root grid (Release, one thread): the 384
// pressure unknowns factorised in 0.045 ms against 0.42 ms (analysis included, as each
// step's new solver needs), the 768 viscous ones of radius 2 in 0.90 ms against 2.98 ms
// (analysis kept), and a solve in 0.033 ms against 0.071 ms.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

namespace qf {

class LevelZeroLU {
public:
  struct Entry {
    std::int64_t row, column;
    double value;
  };
  LevelZeroLU();
  ~LevelZeroLU();
  LevelZeroLU(const LevelZeroLU&) = delete;
  LevelZeroLU& operator=(const LevelZeroLU&) = delete;

  /// Factorise the n x n matrix of `entries` (repeated positions summed). False if it is
  /// singular (a zero pivot).
  bool factorize(std::int64_t n, const std::vector<Entry>& entries);
  /// x = A^{-1} x, in place (x holds n values)
  void solve(double* x);
  /// whether the last factorisation was banded (else sparse)
  bool banded() const { return banded_; }

private:
  bool factorize_band(const std::vector<Entry>& entries);
  void solve_band(double* x) const;
  /// entry (i, j) of the band (and of its factors, once factorised)
  double& band(std::int64_t i, std::int64_t j) { return ab_[std::size_t(kl_ + ku_ + i - j + j * ld_)]; }
  const double& band(std::int64_t i, std::int64_t j) const {
    return ab_[std::size_t(kl_ + ku_ + i - j + j * ld_)];
  }

  std::int64_t n_ = 0, kl_ = 0, ku_ = 0, ld_ = 0;
  bool banded_ = false;
  std::vector<double> ab_;        // the band, by columns, ld_ = 2 kl + ku + 1 rows each
  std::vector<std::int64_t> row_; // the row exchanged with row j at step j
  struct Sparse;
  std::unique_ptr<Sparse> sparse_;
};

} // namespace qf
