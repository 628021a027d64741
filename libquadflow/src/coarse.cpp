// The coarsest level's exact solve, assembled by probing; the choices are in
// solvers/coarse.hpp.
#include "quadflow/solvers/coarse.hpp"

#include "quadflow/solvers/level0_lu.hpp"

#include <stdexcept>

namespace qf {

struct CoarseSolver::Factor {
  LevelZeroLU lu;
  std::vector<double> x;
};

RootGrid::RootGrid(const Tree& tree, int components)
    : nx_(std::int64_t(tree.domain().nx) * tree.block_size()),
      ny_(std::int64_t(tree.domain().ny) * tree.block_size()), components_(components),
      B_(tree.block_size()) {
  const auto& topo = tree.topology();
  const std::int32_t roots = topo.level_begin(1);
  map_.resize(std::size_t(roots) * std::size_t(B_ * B_ * components_));
  for (std::int32_t b = 0; b < roots; ++b)
    for (int j = 0; j < B_; ++j)
      for (int i = 0; i < B_; ++i)
        for (int m = 0; m < components_; ++m)
          map_[((std::size_t(b) * B_ + j) * B_ + i) * components_ + m] =
              unknown(std::int64_t(topo.key(b).x[0]) * B_ + i, std::int64_t(topo.key(b).x[1]) * B_ + j, m);
}

void RootGrid::gather(const Tree& tree, const std::vector<Scalar>& fields, double* x) const {
  const auto P = tree.stride();
  const auto roots = std::int32_t(map_.size() / std::size_t(B_ * B_ * components_));
  for (std::int32_t b = 0; b < roots; ++b)
    for (int m = 0; m < components_; ++m) {
      const double* f = tree.cells(fields[std::size_t(m)], b);
      for (int j = 0; j < B_; ++j)
        for (int i = 0; i < B_; ++i) x[unknown(b, i, j, m)] = f[i + j * P];
    }
}

void RootGrid::scatter(Tree& tree, const std::vector<Scalar>& fields, const double* x) const {
  const auto P = tree.stride();
  const auto roots = std::int32_t(map_.size() / std::size_t(B_ * B_ * components_));
  for (std::int32_t b = 0; b < roots; ++b)
    for (int m = 0; m < components_; ++m) {
      double* f = tree.cells(fields[std::size_t(m)], b);
      for (int j = 0; j < B_; ++j)
        for (int i = 0; i < B_; ++i) f[i + j * P] = x[unknown(b, i, j, m)];
    }
}

CoarseSolver::CoarseSolver(Tree& tree, const std::vector<Scalar>& probe, const std::vector<Scalar>& image,
                           const std::function<void()>& apply, bool bordered)
    : t_(tree), grid_(tree, static_cast<int>(probe.size())), factor_(std::make_unique<Factor>()) {
  const auto& topo = t_.topology();
  const int B = t_.block_size();
  const Domain& d = t_.domain();
  const std::size_t components = probe.size();
  const std::int64_t nx = grid_.nx(), ny = grid_.ny();
  const int cx = d.periodic_x ? 4 : 3, cy = d.periodic_y ? 4 : 3;
  const auto colour = [&](std::ptrdiff_t gi, std::ptrdiff_t gj) { return int(gi % cx) + cx * int(gj % cy); };
  const std::int32_t nroot = topo.level_begin(1);
  const std::int64_t cells = grid_.unknowns();
  std::vector<LevelZeroLU::Entry> entries;
  for (std::size_t m = 0; m < components; ++m)
    for (int q = 0; q < cx * cy; ++q) {
      for (std::int32_t b = 0; b < nroot; ++b)
        for (int j = 0; j < B; ++j)
          for (int i = 0; i < B; ++i) {
            const std::ptrdiff_t gi = std::ptrdiff_t(topo.key(b).x[0]) * B + i;
            const std::ptrdiff_t gj = std::ptrdiff_t(topo.key(b).x[1]) * B + j;
            for (std::size_t c = 0; c < components; ++c)
              t_.at(probe[c], b, i, j) = c == m && colour(gi, gj) == q ? 1.0 : 0.0;
          }
      apply();
      for (std::int32_t b = 0; b < nroot; ++b)
        for (int j = 0; j < B; ++j)
          for (int i = 0; i < B; ++i) {
            const std::ptrdiff_t gi = std::ptrdiff_t(topo.key(b).x[0]) * B + i;
            const std::ptrdiff_t gj = std::ptrdiff_t(topo.key(b).x[1]) * B + j;
            // the one cell of colour q in the 3 x 3 neighbourhood (wrapped where periodic)
            for (int dj = -1; dj <= 1; ++dj)
              for (int di = -1; di <= 1; ++di) {
                std::ptrdiff_t ni = gi + di, nj = gj + dj;
                if (d.periodic_x) ni = (ni + nx) % nx;
                if (d.periodic_y) nj = (nj + ny) % ny;
                if (ni < 0 || ni >= nx || nj < 0 || nj >= ny || colour(ni, nj) != q) continue;
                const std::int64_t column = grid_.unknown(ni, nj, int(m));
                for (std::size_t r = 0; r < components; ++r) {
                  const double value = t_.at(image[r], b, i, j);
                  if (value != 0.0) entries.push_back({grid_.unknown(b, i, j, int(r)), column, value});
                }
              }
          }
    }
  const std::ptrdiff_t size = bordered ? cells + 1 : cells;
  if (bordered)
    for (std::ptrdiff_t k = 0; k < cells; ++k) {
      entries.push_back({k, cells, 1.0});
      entries.push_back({cells, k, 1.0});
    }
  if (!factor_->lu.factorize(size, entries))
    throw std::runtime_error("the coarsest-level operator could not be factorised (a singular problem?)");
  factor_->x.assign(std::size_t(size), 0.0);
}

CoarseSolver::~CoarseSolver() = default;

void CoarseSolver::solve(const std::vector<Scalar>& rhs, const std::vector<Scalar>& out) {
  std::fill(factor_->x.begin(), factor_->x.end(), 0.0); // (the bordered row's right-hand side)
  grid_.gather(t_, rhs, factor_->x.data());
  factor_->lu.solve(factor_->x.data());
  grid_.scatter(t_, out, factor_->x.data());
}

} // namespace qf
