// The level-0 factorisation, banded or sparse; the choices are in solvers/level0_lu.hpp.
#include "quadflow/solvers/level0_lu.hpp"

#include <Eigen/SparseCore>
#include <Eigen/SparseLU>

#include <algorithm>
#include <cmath>

namespace qf {

namespace {
/// The band's factorisation work (multiply-adds) at or below which it is taken: a few ms.
constexpr double band_work_max = 2e7;
} // namespace

struct LevelZeroLU::Sparse {
  Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
  std::vector<int> outer, inner; // the pattern lu was analysed for
  Eigen::VectorXd rhs, x;
};

LevelZeroLU::LevelZeroLU() = default;
LevelZeroLU::~LevelZeroLU() = default;

bool LevelZeroLU::factorize(std::int64_t n, const std::vector<Entry>& entries) {
  n_ = n;
  kl_ = ku_ = 0;
  for (const auto& e : entries)
    if (e.value != 0.0) {
      kl_ = std::max(kl_, e.row - e.column);
      ku_ = std::max(ku_, e.column - e.row);
    }
  banded_ = double(n_) * double(kl_) * double(kl_ + ku_) <= band_work_max;
  if (banded_) return factorize_band(entries);

  if (!sparse_) sparse_ = std::make_unique<Sparse>();
  auto& s = *sparse_;
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(entries.size());
  for (const auto& e : entries)
    triplets.emplace_back(static_cast<Eigen::Index>(e.row), static_cast<Eigen::Index>(e.column), e.value);
  Eigen::SparseMatrix<double> A(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  A.setFromTriplets(triplets.begin(), triplets.end());
  A.makeCompressed();
  const int* outer = A.outerIndexPtr();
  const int* inner = A.innerIndexPtr();
  const auto n_outer = static_cast<std::size_t>(A.outerSize()) + 1,
             n_inner = static_cast<std::size_t>(A.nonZeros());
  if (s.outer.size() != n_outer || s.inner.size() != n_inner ||
      !std::equal(s.outer.begin(), s.outer.end(), outer) ||
      !std::equal(s.inner.begin(), s.inner.end(), inner)) {
    s.lu.analyzePattern(A);
    s.outer.assign(outer, outer + n_outer);
    s.inner.assign(inner, inner + n_inner);
  }
  s.lu.factorize(A);
  s.rhs.resize(static_cast<Eigen::Index>(n));
  s.x.resize(static_cast<Eigen::Index>(n));
  return s.lu.info() == Eigen::Success;
}

// LAPACK's dgbtf2, unblocked: at step j the pivot is the largest of column j's kl entries
// below the diagonal and the diagonal, its row exchanged with row j over the columns the
// rows reach so far (up to ju), then the column below the pivot scaled and the rank-one
// update applied column by column.
bool LevelZeroLU::factorize_band(const std::vector<Entry>& entries) {
  ld_ = 2 * kl_ + ku_ + 1;
  ab_.assign(std::size_t(ld_ * n_), 0.0);
  row_.resize(std::size_t(n_));
  for (const auto& e : entries) band(e.row, e.column) += e.value;
  std::int64_t ju = 0; // the last column the rows exchanged so far reach
  for (std::int64_t j = 0; j < n_; ++j) {
    const std::int64_t km = std::min(kl_, n_ - 1 - j);
    double* col = &band(j, j); // col[r] = A(j + r, j)
    std::int64_t p = 0;
    for (std::int64_t r = 1; r <= km; ++r)
      if (std::abs(col[r]) > std::abs(col[p])) p = r;
    row_[std::size_t(j)] = j + p;
    if (!(col[p] != 0.0) || !std::isfinite(col[p])) return false;
    ju = std::max(ju, std::min(j + ku_ + p, n_ - 1));
    if (p != 0)
      for (std::int64_t c = j; c <= ju; ++c) std::swap(band(j, c), band(j + p, c));
    const double inverse = 1.0 / col[0];
    for (std::int64_t r = 1; r <= km; ++r) col[r] *= inverse;
    for (std::int64_t c = j + 1; c <= ju; ++c) {
      double* cc = &band(j, c); // cc[r] = A(j + r, c)
      const double a = cc[0];
      if (a == 0.0) continue;
      for (std::int64_t r = 1; r <= km; ++r) cc[r] -= col[r] * a;
    }
  }
  return true;
}

void LevelZeroLU::solve_band(double* x) const {
  for (std::int64_t j = 0; j < n_; ++j) { // L: the exchanges and the unit lower band
    const std::int64_t p = row_[std::size_t(j)];
    if (p != j) std::swap(x[j], x[p]);
    const std::int64_t km = std::min(kl_, n_ - 1 - j);
    const double* col = &band(j, j); // col[r] = L(j + r, j)
    const double v = x[j];
    for (std::int64_t r = 1; r <= km; ++r) x[j + r] -= col[r] * v;
  }
  for (std::int64_t j = n_ - 1; j >= 0; --j) { // U: kl + ku diagonals above its own
    x[j] /= band(j, j);
    const double v = x[j];
    for (std::int64_t i = std::max<std::int64_t>(0, j - kl_ - ku_); i < j; ++i) x[i] -= band(i, j) * v;
  }
}

void LevelZeroLU::solve(double* x) {
  if (banded_) return solve_band(x);
  auto& s = *sparse_;
  for (std::int64_t k = 0; k < n_; ++k) s.rhs[static_cast<Eigen::Index>(k)] = x[k];
  s.x = s.lu.solve(s.rhs);
  for (std::int64_t k = 0; k < n_; ++k) x[k] = s.x[static_cast<Eigen::Index>(k)];
}

} // namespace qf
