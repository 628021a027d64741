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

std::ptrdiff_t CoarseSolver::index(std::int32_t b, int i, int j, std::size_t m) const {
  const auto& k = t_.topology().key(b);
  const int B = t_.block_size();
  const std::ptrdiff_t gi = std::ptrdiff_t(k.x[0]) * B + i, gj = std::ptrdiff_t(k.x[1]) * B + j;
  return std::ptrdiff_t(components_) * (gi + gj * nx_) + std::ptrdiff_t(m);
}

CoarseSolver::CoarseSolver(Tree& tree, const std::vector<Scalar>& probe, const std::vector<Scalar>& image,
                           const std::function<void()>& apply, bool bordered)
    : t_(tree), components_(probe.size()), factor_(std::make_unique<Factor>()) {
  const auto& topo = t_.topology();
  const int B = t_.block_size();
  const Domain& d = t_.domain();
  nx_ = std::ptrdiff_t(d.nx) * B;
  ny_ = std::ptrdiff_t(d.ny) * B;
  const int cx = d.periodic_x ? 4 : 3, cy = d.periodic_y ? 4 : 3;
  const auto colour = [&](std::ptrdiff_t gi, std::ptrdiff_t gj) { return int(gi % cx) + cx * int(gj % cy); };
  const std::int32_t nroot = topo.level_begin(1);
  const auto cells = std::ptrdiff_t(components_) * nx_ * ny_;
  std::vector<LevelZeroLU::Entry> entries;
  for (std::size_t m = 0; m < components_; ++m)
    for (int q = 0; q < cx * cy; ++q) {
      for (std::int32_t b = 0; b < nroot; ++b)
        for (int j = 0; j < B; ++j)
          for (int i = 0; i < B; ++i) {
            const std::ptrdiff_t gi = std::ptrdiff_t(topo.key(b).x[0]) * B + i;
            const std::ptrdiff_t gj = std::ptrdiff_t(topo.key(b).x[1]) * B + j;
            for (std::size_t c = 0; c < components_; ++c)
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
                if (d.periodic_x) ni = (ni + nx_) % nx_;
                if (d.periodic_y) nj = (nj + ny_) % ny_;
                if (ni < 0 || ni >= nx_ || nj < 0 || nj >= ny_ || colour(ni, nj) != q) continue;
                const std::ptrdiff_t column =
                    std::ptrdiff_t(components_) * (ni + nj * nx_) + std::ptrdiff_t(m);
                for (std::size_t r = 0; r < components_; ++r) {
                  const double value = t_.at(image[r], b, i, j);
                  if (value != 0.0) entries.push_back({index(b, i, j, r), column, value});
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
  const int B = t_.block_size();
  const std::int32_t nroot = t_.topology().level_begin(1);
  std::fill(factor_->x.begin(), factor_->x.end(), 0.0); // (the bordered row's right-hand side)
  for (std::int32_t b = 0; b < nroot; ++b)
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i)
        for (std::size_t m = 0; m < components_; ++m)
          factor_->x[std::size_t(index(b, i, j, m))] = t_.at(rhs[m], b, i, j);
  factor_->lu.solve(factor_->x.data());
  for (std::int32_t b = 0; b < nroot; ++b)
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i)
        for (std::size_t m = 0; m < components_; ++m)
          t_.at(out[m], b, i, j) = factor_->x[std::size_t(index(b, i, j, m))];
}

} // namespace qf
