// The Galerkin hierarchy's algebra against the same products formed densely: on a uniform
// tree, each level's stencils applied to a random vector equal R A P applied to it, with P
// the bilinear prolongation (homogeneous Dirichlet ghosts -1, Neumann ghosts +1), R its
// transpose over 4 and A the finer level's operator, the leaves' own stencils folded at the
// sides the same way. One scalar and one coupled two-component operator.
#include <quadflow/solvers/galerkin.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

namespace {

using qf::Side;

/// A dense operator on an n x n cell grid with C components, unknown (i + j n) C + m.
struct Dense {
  int n, C;
  std::vector<double> a; // row-major
  double& at(int r, int c) {
    return a[static_cast<std::size_t>(r) * static_cast<std::size_t>(n * n * C) + c];
  }
  double at(int r, int c) const {
    return a[static_cast<std::size_t>(r) * static_cast<std::size_t>(n * n * C) + c];
  }
  Dense(int n_, int C_) : n(n_), C(C_), a(static_cast<std::size_t>(n_ * n_ * C_) * (n_ * n_ * C_), 0.0) {}
};

/// ghost factors: Dirichlet on the left and bottom (-1), Neumann on the right and top (+1)
double factor(int side_x, int side_y) {
  double f = 1.0;
  if (side_x < 0) f *= -1.0;
  if (side_y < 0) f *= -1.0;
  return f;
}

/// the leaves' stencil of this test, at global cell (gx, gy) of an n-cell-wide grid of
/// cell size h: a variable-coefficient 5-point operator per component plus a coupling of
/// the two components through the diagonal neighbours
void stencil_at(int C, double x, double y, double h, double* s) {
  const double inv_h2 = 1.0 / (h * h);
  for (int m = 0; m < C; ++m) {
    double* d = s + (m * C + m) * 9;
    const double k = 1.0 + 0.5 * std::sin(3 * x + m) * std::cos(2 * y);
    d[3] += k * inv_h2;
    d[5] += 1.3 * k * inv_h2;
    d[1] += 0.8 * k * inv_h2;
    d[7] += 1.1 * k * inv_h2;
    d[4] += -(4.2 * k) * inv_h2 - 2.0;
    if (C == 2) {
      double* o = s + (m * C + (1 - m)) * 9;
      const double w = 0.25 * k * inv_h2;
      o[0] += w;
      o[8] += w;
      o[2] -= w;
      o[6] -= w;
    }
  }
}

/// the fine operator of the test on the n x n grid (the same stencil, folded)
Dense fine_operator(int n, int C) {
  Dense A(n, C);
  const double h = 1.0 / n;
  std::vector<double> s(static_cast<std::size_t>(C * C * 9));
  for (int gy = 0; gy < n; ++gy)
    for (int gx = 0; gx < n; ++gx) {
      std::fill(s.begin(), s.end(), 0.0);
      stencil_at(C, (gx + 0.5) * h, (gy + 0.5) * h, h, s.data());
      for (int m = 0; m < C; ++m)
        for (int k = 0; k < C; ++k)
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              int x = gx + dx, y = gy + dy;
              const int sx = x < 0 ? -1 : x >= n ? 1 : 0, sy = y < 0 ? -1 : y >= n ? 1 : 0;
              const double f = factor(sx, sy);
              x = std::clamp(x, 0, n - 1);
              y = std::clamp(y, 0, n - 1);
              A.at((gx + gy * n) * C + m, (x + y * n) * C + k) +=
                  f * s[(m * C + k) * 9 + (dy + 1) * 3 + dx + 1];
            }
    }
  return A;
}

/// R A P: P bilinear from the nc grid to 2 nc, ghosts folded; R = P^T / 4
Dense galerkin(const Dense& A) {
  const int nf = A.n, nc = nf / 2, C = A.C;
  const int Nf = nf * nf * C, Nc = nc * nc * C;
  std::vector<double> P(static_cast<std::size_t>(Nf) * Nc, 0.0); // Nf x Nc
  for (int J = 0; J < nf; ++J)
    for (int I = 0; I < nf; ++I)
      for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b) {
          int x = (I >> 1) + (a ? ((I & 1) ? 1 : -1) : 0), y = (J >> 1) + (b ? ((J & 1) ? 1 : -1) : 0);
          double w = (a ? 0.25 : 0.75) * (b ? 0.25 : 0.75);
          const int sx = x < 0 ? -1 : x >= nc ? 1 : 0, sy = y < 0 ? -1 : y >= nc ? 1 : 0;
          w *= factor(sx, sy);
          x = std::clamp(x, 0, nc - 1);
          y = std::clamp(y, 0, nc - 1);
          for (int m = 0; m < C; ++m)
            P[static_cast<std::size_t>((I + J * nf) * C + m) * Nc + (x + y * nc) * C + m] += w;
        }
  std::vector<double> AP(static_cast<std::size_t>(Nf) * Nc, 0.0);
  for (int r = 0; r < Nf; ++r)
    for (int k = 0; k < Nf; ++k) {
      const double v = A.at(r, k);
      if (v == 0.0) continue;
      for (int c = 0; c < Nc; ++c)
        AP[static_cast<std::size_t>(r) * Nc + c] += v * P[static_cast<std::size_t>(k) * Nc + c];
    }
  Dense out(nc, C);
  for (int k = 0; k < Nf; ++k)
    for (int r = 0; r < Nc; ++r) {
      const double p = P[static_cast<std::size_t>(k) * Nc + r];
      if (p == 0.0) continue;
      for (int c = 0; c < Nc; ++c) out.at(r, c) += 0.25 * p * AP[static_cast<std::size_t>(k) * Nc + c];
    }
  return out;
}

void check_levels(int C) {
  const int B = 8, L = 5; // cell levels 3 (root), 4, 5: tree levels 0, 1, 2
  qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 1, 1}, {B, L});
  for (;;) {
    const auto st = t.adapt_cells(
        [&](std::int32_t b, int, int) { return t.level(b) < L ? qf::Decision::refine : qf::Decision::keep; });
    if (st.refined == 0) break;
  }
  qf::Fields e, f, w, in, out;
  for (int m = 0; m < C; ++m) {
    for (auto* fs : {&e, &f, &w, &in, &out}) {
      const auto s = t.add_scalar(t.unused_name("g"));
      t.set_bc(s, Side::left, qf::dirichlet(0.0));
      t.set_bc(s, Side::bottom, qf::dirichlet(0.0));
      t.set_bc(s, Side::right, qf::neumann(0.0));
      t.set_bc(s, Side::top, qf::neumann(0.0));
      fs->push_back(s);
    }
  }
  qf::GalerkinMG mg(t, e, f, w);
  mg.build([&](std::int32_t b, double* s) {
    const double h = t.h(b);
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i)
        stencil_at(C, t.x(b, i), t.y(b, j), h, s + std::size_t(i + j * B) * C * C * 9);
  });
  // the dense operators, finest first
  std::vector<Dense> dense;
  dense.push_back(fine_operator(1 << L, C));
  dense.push_back(galerkin(dense.back()));
  dense.push_back(galerkin(dense.back()));
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const int depth = t.topology().depth();
  ASSERT_EQ(depth, 2);
  for (int k = depth; k >= 0; --k) {
    const Dense& A = dense[static_cast<std::size_t>(depth - k)];
    const int n = A.n;
    const double h = 1.0 / n;
    std::vector<double> v(static_cast<std::size_t>(n * n * C));
    for (auto& x : v) x = unit(gen);
    const auto& topo = t.topology();
    for (std::int32_t b = topo.level_begin(k); b < topo.level_begin(k + 1); ++b)
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i) {
          const int gx = static_cast<int>(t.x(b, i) / h), gy = static_cast<int>(t.y(b, j) / h);
          for (int m = 0; m < C; ++m)
            t.at(in[m], b, i, j) = v[static_cast<std::size_t>((gx + gy * n) * C + m)];
        }
    mg.apply_level(k, in, out);
    double worst = 0.0, scale = 0.0;
    for (std::int32_t b = topo.level_begin(k); b < topo.level_begin(k + 1); ++b)
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i) {
          const int gx = static_cast<int>(t.x(b, i) / h), gy = static_cast<int>(t.y(b, j) / h);
          for (int m = 0; m < C; ++m) {
            double expected = 0.0;
            const int r = (gx + gy * n) * C + m;
            for (int c = 0; c < n * n * C; ++c) expected += A.at(r, c) * v[static_cast<std::size_t>(c)];
            worst = std::max(worst, std::abs(t.at(out[m], b, i, j) - expected));
            scale = std::max(scale, std::abs(expected));
          }
        }
    std::printf("C = %d, level %d (%d^2): largest difference %.2e of %.2e\n", C, k, n, worst, scale);
    EXPECT_LE(worst, 1e-12 * scale) << "level " << k;
  }
}

} // namespace

TEST(Galerkin, ScalarLevelsAreTheDenseProducts) { check_levels(1); }

TEST(Galerkin, CoupledLevelsAreTheDenseProducts) { check_levels(2); }
