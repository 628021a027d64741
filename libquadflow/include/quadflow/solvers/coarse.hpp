// The exact solve on the coarsest level (the root blocks' grid), shared by the solvers.
//
// The level's operator is not written out by hand: it is assembled by probing the same
// stencil the relaxation uses (the caller's `apply`, with the cut-at-level-0 ghosts and the
// homogeneous boundary conditions of the correction), so the coarse matrix holds exactly
// what the relaxation sees, cross terms and boundary conditions included. A stencil that
// reaches one cell around each cell needs few probes: with colours (gi mod 3, gj mod 3)
// every 3 x 3 neighbourhood sees each colour once, so 9 probes per component recover every
// entry (4 colours per direction across a periodic side, whose extent, a multiple of the
// block size >= 4, 3 may not divide). The matrix is factorised once (solvers/level0_lu.hpp: a band LU, or
// Eigen's sparse LU where the band is wide).
//
// `bordered` adds the mean as a constraint, [A 1; 1^T 0] [e; mu] = [r; 0], for problems
// whose null space is the constants (pure Neumann or periodic without lambda): it gives the
// zero-mean correction, mu taking up what is incompatible in r.
#pragma once

#include "quadflow/tree/tree.hpp"

#include <cstddef>
#include <functional>
#include <memory>
#include <vector>

namespace qf {

/// The numbering of the coarsest level's unknowns that its matrices use (this solver's and
/// the Galerkin hierarchy's): cell (i, j) of root block b, component m, is unknown
/// C (gx + gy nx) + m, with (gx, gy) the cell on the root grid, nx cells wide. Row by row,
/// so that the matrix is a band (solvers/level0_lu.hpp).
class RootGrid {
public:
  RootGrid() = default;
  RootGrid(const Tree& tree, int components);
  std::int64_t nx() const { return nx_; }
  std::int64_t ny() const { return ny_; }
  std::int64_t unknowns() const { return nx_ * ny_ * components_; }
  /// the unknown of cell (gx, gy) of the root grid, component m
  std::int64_t unknown(std::int64_t gx, std::int64_t gy, int m) const {
    return (gx + gy * nx_) * components_ + m;
  }
  /// the unknown of root block b's cell (i, j), component m
  std::int64_t unknown(std::int32_t b, int i, int j, int m) const {
    return map_[((std::size_t(b) * std::size_t(B_) + std::size_t(j)) * std::size_t(B_) + std::size_t(i)) *
                    std::size_t(components_) +
                std::size_t(m)];
  }
  /// x[unknown] = the fields (one per component) on the root blocks
  void gather(const Tree& tree, const std::vector<Scalar>& fields, double* x) const;
  /// the fields on the root blocks = x[unknown]
  void scatter(Tree& tree, const std::vector<Scalar>& fields, const double* x) const;

private:
  std::int64_t nx_ = 0, ny_ = 0;
  int components_ = 0, B_ = 0;
  std::vector<std::int64_t> map_; // unknown(b, i, j, m) at ((b B + j) B + i) C + m
};

class CoarseSolver {
public:
  /// probe, image: work fields (one per component) on which apply() acts, image = A probe,
  /// on the root blocks.
  CoarseSolver(Tree& tree, const std::vector<Scalar>& probe, const std::vector<Scalar>& image,
               const std::function<void()>& apply, bool bordered);
  ~CoarseSolver();
  /// out = A^{-1} rhs on the root blocks, componentwise
  void solve(const std::vector<Scalar>& rhs, const std::vector<Scalar>& out);

private:
  struct Factor;
  Tree& t_;
  RootGrid grid_;
  std::unique_ptr<Factor> factor_;
};

} // namespace qf
