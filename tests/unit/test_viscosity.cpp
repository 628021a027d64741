// The implicit viscous operator div(2 eta D(u)) + lambda u = b on the multigrid cycle:
// second order against a manufactured solution with variable viscosity, on uniform and
// adaptive trees, grid-independent convergence of the coupled relaxation, and the same bits
// on 1 and 2 threads.
#include <quadflow/solvers/viscosity.hpp>
#include <quadflow/tree/iterate.hpp>

#include "fixed_point.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <memory>
#include <utility>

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

/// The manufactured problem on a tree refined to `level`, and to `inner` in a band. With
/// `at_points` the solver is given eta itself at every face and vertex of the leaves
/// (StressPoints) and the cell eta is set to 1, wrong everywhere: only the given values can
/// make the solution second order.
Solved solve(int level, int inner, bool at_points = false, bool galerkin = false, int block_size = 8) {
  auto owned = std::make_unique<qf::Tree>(qf::Domain{-0.5, -0.5, 1.0, 1, 1},
                                          qf::TreeOptions{block_size, std::max(level, inner)});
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
    for (int j = 0; j < block_size; ++j)
      for (int i = 0; i < block_size; ++i) {
        const double x = t.x(blk, i), y = t.y(blk, j);
        t.at(b.x, blk, i, j) = rhs_u(x, y);
        t.at(b.y, blk, i, j) = rhs_v(x, y);
        t.at(lam, blk, i, j) = lambda;
        t.at(e, blk, i, j) = at_points ? 1.0 : eta(x, y);
      }
  qf::StressPoints points;
  if (at_points) {
    points = qf::add_stress_points(t, "eta");
    const int B = t.block_size();
    for (const auto blk : t.leaves()) {
      double* fx = t.face_x(points.faces, blk);
      double* fy = t.face_y(points.faces, blk);
      const double h = t.h(blk);
      for (int j = 0; j <= B; ++j)
        for (int i = 0; i <= B; ++i) {
          const double x = t.x(blk, i), y = t.y(blk, j);
          t.at(points.vertices, blk, i, j) = eta(x - 0.5 * h, y - 0.5 * h);
          if (j < B) fx[i + j * (B + 1)] = eta(x - 0.5 * h, y);
          if (i < B) fy[i + j * B] = eta(x, y - 0.5 * h);
        }
    }
  } else {
    for (auto side : {Side::left, Side::right, Side::bottom, Side::top})
      t.set_bc(e, side, qf::dirichlet(eta));
  }
  for (auto side : {Side::left, Side::right, Side::bottom, Side::top}) {
    t.set_bc(u.x, side, qf::dirichlet(U));
    t.set_bc(u.y, side, qf::dirichlet(V));
  }
  qf::Viscosity viscosity(t, u, b, e, lam, points);
  Solved s;
  qf::MGParams params;
  params.galerkin = galerkin;
  s.stats = viscosity.solve(params);
  s.error = 0.0;
  for (const auto blk : t.leaves())
    for (int j = 0; j < block_size; ++j)
      for (int i = 0; i < block_size; ++i) {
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

// The default block side (8) is swept by loops compiled for it, any other by the same code
// with its sizes at run time: on a uniform tree the cells and the discrete operator are the
// same whatever the side, so the solutions agree to the solver's tolerance; on the adaptive
// band (refined block by block, so its extent follows the side) each is as accurate.
TEST(Viscosity, TheBlockSideChangesNeitherTheOperatorNorTheOrder) {
  const auto reference = solve(6, 0);
  const auto band_reference = solve(5, 7);
  for (const int B : {4, 16}) {
    const auto s = solve(6, 0, false, false, B);
    std::printf("uniform 6, B = %d: error %.6e (B = 8: %.6e), %d cycles\n", B, s.error, reference.error,
                s.stats.cycles);
    EXPECT_TRUE(s.stats.converged);
    EXPECT_NEAR(s.error, reference.error, 1e-4 * reference.error) << "B = " << B;
    const auto band = solve(5, 7, false, false, B);
    std::printf("adaptive 5/7, B = %d: error %.4e (B = 8: %.4e), %d cycles\n", B, band.error,
                band_reference.error, band.stats.cycles);
    EXPECT_TRUE(band.stats.converged);
    EXPECT_LE(band.error, 1.5 * band_reference.error) << "B = " << B;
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

TEST(Viscosity, GivenStressViscositiesReplaceTheHarmonicMeans) {
  // the exact eta at the faces and vertices, the cell eta 1 (the harmonic means of which
  // would be the operator of eta = 1): second order on the uniform and the adaptive trees,
  // with the rediscretised cycle (whose coarse levels see the cells' 1: a poorer
  // preconditioner) and with the Galerkin cycle (whose levels follow the leaves' values)
  for (const bool galerkin : {false, true})
    for (const int extra : {0, 2}) {
      double previous = 0.0;
      for (int level = 5; level <= 7; ++level) {
        const auto s = solve(level, extra ? level + extra : 0, true, galerkin);
        std::printf("given at the stresses, %s, %s %d: error %.4e, %d cycles\n",
                    galerkin ? "Galerkin" : "rediscretised", extra ? "adaptive" : "uniform", level, s.error,
                    s.stats.cycles);
        EXPECT_TRUE(s.stats.converged);
        EXPECT_LE(s.stats.cycles, galerkin ? 16 : 24); // measured 7-14 and 14-19
        if (previous > 0) {
          EXPECT_GE(std::log2(previous / s.error), 1.8) << level << (galerkin ? " Galerkin" : "");
        }
        previous = s.error;
      }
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

namespace {
/// The viscous step of a stiff region in a soft fluid: eta = contrast inside, 1 outside
/// (or the reverse), lambda = -100, b = (exp(-20 r^2), x), no-slip walls. `inside` says
/// where the stiff region is; the tree is level 6, refined to level 8 along the circle of
/// radius 0.2 (`adaptive`), or uniform at level `uniform`.
struct Jump {
  std::unique_ptr<qf::Tree> tree;
  qf::Vector u;
  qf::Scalar eta;
  std::unique_ptr<qf::Viscosity> viscosity;
};
Jump jump_problem(double inner, double outer, const std::function<bool(double, double)>& inside,
                  int uniform = 0) {
  Jump p;
  p.tree = std::make_unique<qf::Tree>(qf::Domain{-0.5, -0.5, 1.0, 1, 1},
                                      qf::TreeOptions{8, uniform ? uniform : 8});
  qf::Tree& t = *p.tree;
  for (;;) {
    const auto st = t.adapt_cells([&](std::int32_t b, int i, int j) {
      const double dist = std::abs(std::hypot(t.x(b, i), t.y(b, j)) - 0.2);
      if (uniform) return t.level(b) < uniform ? Decision::refine : Decision::keep;
      return t.level(b) < 6 || (dist < 0.05 && t.level(b) < 8) ? Decision::refine : Decision::keep;
    });
    if (st.refined == 0) break;
  }
  p.u = t.add_vector("u");
  auto b = t.add_vector("b");
  auto e = t.add_scalar("eta");
  p.eta = e;
  auto lam = t.add_scalar("lambda");
  for (const auto blk : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) {
        const double x = t.x(blk, i), y = t.y(blk, j);
        t.at(b.x, blk, i, j) = std::exp(-20 * (x * x + y * y));
        t.at(b.y, blk, i, j) = x;
        t.at(e, blk, i, j) = inside(x, y) ? inner : outer;
        t.at(lam, blk, i, j) = -100.0;
      }
  for (auto side : {Side::left, Side::right, Side::bottom, Side::top}) {
    t.set_bc(p.u.x, side, qf::dirichlet(0.0));
    t.set_bc(p.u.y, side, qf::dirichlet(0.0));
  }
  p.viscosity = std::make_unique<qf::Viscosity>(t, p.u, b, e, lam);
  return p;
}
const auto disk = [](double x, double y) { return std::hypot(x, y) < 0.2; };
/// a stiff layer on the bottom wall whose top crosses the refined band, so that the jump of
/// eta crosses resolution jumps
const auto layer = [](double x, double y) { return y < -0.1 + 0.1 * std::sin(6 * x); };
/// the largest difference of two solutions of the same problem, and the largest |u| of the first
std::pair<double, double> largest_difference(const Jump& a, const Jump& b) {
  double diff = 0.0, scale = 0.0;
  for (const auto blk : a.tree->leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i)
        for (const auto comp : {&qf::Vector::x, &qf::Vector::y}) {
          const double va = a.tree->at(a.u.*comp, blk, i, j), vb = b.tree->at(b.u.*comp, blk, i, j);
          diff = std::max(diff, std::abs(va - vb));
          scale = std::max(scale, std::abs(va));
        }
  return {diff, scale};
}
} // namespace

TEST(Viscosity, ViscosityContrastsUpTo1e6ConvergeWithGalerkinBiCGStab) {
  // BiCGStab preconditioned by the sawtooth cycle on Galerkin coarse operators, to 1e-6
  // relative on the max norm of the residual (with eta = 1e6, lambda = -100 and h = 1/256
  // the residual's round-off floor is about 1e-7 relative). Measured iterations: stiff disk
  // 7, 10, 12 at 1e2, 1e4, 1e6; soft disk 4; stiff layer across resolution jumps 12, 15.
  qf::MGParams params;
  params.galerkin = true;
  params.tolerance = 1e-6;
  params.max_cycles = 40;
  struct Case {
    const char* name;
    double inner, outer;
    std::function<bool(double, double)> inside;
    int cap;
  };
  const Case cases[] = {{"stiff disk 1e2", 1e2, 1.0, disk, 12},   {"stiff disk 1e4", 1e4, 1.0, disk, 12},
                        {"stiff disk 1e6", 1e6, 1.0, disk, 12},   {"soft disk 1e-6", 1e-6, 1.0, disk, 6},
                        {"stiff layer 1e4", 1e4, 1.0, layer, 16}, {"stiff layer 1e6", 1e6, 1.0, layer, 16}};
  for (const auto& c : cases) {
    auto p = jump_problem(c.inner, c.outer, c.inside);
    const auto st = p.viscosity->solve_bicgstab(params);
    std::printf("%s: %d iterations (%d cycles), residual %.2e -> %.2e\n", c.name, st.iterations, st.cycles,
                st.residual_before, st.residual_after);
    EXPECT_TRUE(st.converged) << c.name;
    EXPECT_LE(st.iterations, c.cap) << c.name;
  }
}

TEST(Viscosity, GalerkinAndRediscretisedCyclesReachTheSameSolution) {
  // the stiff disk at 1e4: both preconditioners, converged to 1e-8 relative (the round-off
  // floor is near 3e-9), give the same velocity to 1e-9 of its maximum (measured 2e-11);
  // the rediscretised cycle needs 21 BiCGStab iterations here, the Galerkin one 13
  qf::MGParams params;
  params.tolerance = 1e-8;
  params.max_cycles = 60;
  auto a = jump_problem(1e4, 1.0, disk);
  auto b = jump_problem(1e4, 1.0, disk);
  const auto sa = a.viscosity->solve_bicgstab(params);
  params.galerkin = true;
  const auto sb = b.viscosity->solve_bicgstab(params);
  ASSERT_TRUE(sa.converged);
  ASSERT_TRUE(sb.converged);
  const auto [diff, scale] = largest_difference(a, b);
  std::printf("iterations %d and %d; largest difference %.2e of %.2e\n", sa.iterations, sb.iterations, diff,
              scale);
  EXPECT_LE(diff, 1e-9 * scale);
  EXPECT_LT(sb.iterations, sa.iterations);
}

TEST(Viscosity, GalerkinSolveHasTheSameBitsOnOneAndTwoThreads) {
  const int threads = omp_get_max_threads();
  qf::MGParams params;
  params.galerkin = true;
  params.tolerance = 1e-6;
  omp_set_num_threads(1);
  auto one = jump_problem(1e4, 1.0, layer);
  const auto s1 = one.viscosity->solve_bicgstab(params);
  omp_set_num_threads(2);
  auto two = jump_problem(1e4, 1.0, layer);
  const auto s2 = two.viscosity->solve_bicgstab(params);
  omp_set_num_threads(threads);
  ASSERT_EQ(s1.iterations, s2.iterations);
  for (const auto comp : {&qf::Vector::x, &qf::Vector::y}) {
    const auto& p = one.tree->data(one.u.*comp);
    const auto& q = two.tree->data(two.u.*comp);
    ASSERT_EQ(p.size(), q.size());
    EXPECT_EQ(std::memcmp(p.data(), q.data(), p.size() * sizeof(double)), 0);
  }
}

TEST(Viscosity, RefreshTakesNewViscositiesWithoutNewFields) {
  // one solver, eta changed from a soft disk to a stiff one and refresh() called: the same
  // bits as a solver made for the stiff disk, and the tree has no more fields than before
  qf::MGParams params;
  params.galerkin = true;
  params.tolerance = 1e-6;
  auto p = jump_problem(1e-3, 1.0, disk);
  p.viscosity->solve_bicgstab(params);
  qf::Tree& t = *p.tree;
  const int scalars = t.scalar_count(), faces = t.face_count();
  for (const auto blk : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) t.at(p.eta, blk, i, j) = disk(t.x(blk, i), t.y(blk, j)) ? 1e4 : 1.0;
  std::fill(t.data(p.u.x).begin(), t.data(p.u.x).end(), 0.0);
  std::fill(t.data(p.u.y).begin(), t.data(p.u.y).end(), 0.0);
  p.viscosity->refresh();
  const auto st = p.viscosity->solve_bicgstab(params);
  EXPECT_TRUE(st.converged);
  EXPECT_EQ(t.scalar_count(), scalars);
  EXPECT_EQ(t.face_count(), faces);
  auto q = jump_problem(1e4, 1.0, disk);
  q.viscosity->solve_bicgstab(params);
  for (const auto comp : {&qf::Vector::x, &qf::Vector::y})
    for (const auto blk : t.leaves())
      for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 8; ++i) ASSERT_EQ(t.at(p.u.*comp, blk, i, j), q.tree->at(q.u.*comp, blk, i, j));
}

TEST(Viscosity, ConjugateGradientOnAUniformTree) {
  // the symmetric case: a uniform tree (no resolution jumps), the operator symmetric and
  // definite; CG preconditioned by the symmetric Galerkin V(2, 2) cycle reaches 1e-6 in 4
  // iterations at eta = 1, and with the stiff disk of 1e6 in 18 (256^2)
  qf::MGParams params;
  params.tolerance = 1e-6;
  params.max_cycles = 40;
  for (const double contrast : {1.0, 1e6}) {
    auto p = jump_problem(contrast, 1.0, disk, 8);
    const auto st = p.viscosity->solve_cg(params);
    std::printf("contrast %.0e: %d CG iterations, residual %.2e -> %.2e\n", contrast, st.iterations,
                st.residual_before, st.residual_after);
    EXPECT_TRUE(st.converged);
    EXPECT_LE(st.iterations, contrast == 1.0 ? 6 : 20);
  }
}

namespace {
/// Steady layered Couette flow: the bottom at rest, the top at speed 1, periodic in x, eta
/// per horizontal layer; the exact velocity is piecewise linear, its slope in each layer
/// proportional to 1 / eta (the shear stress is the same in every layer). The errors are of
/// u and |v| at the cell centres.
struct CouetteErrors {
  double max_uncut = 0.0; ///< largest error over the cells no interface cuts
  double l1 = 0.0;        ///< L1 error over all cells
};
CouetteErrors layered_couette(int level, int fine, const std::vector<double>& bounds,
                              const std::vector<double>& etas, const std::function<bool(double)>& refine,
                              qf::MGStats& st) {
  qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 1, 1, true, false}, {8, std::max(level, fine)});
  for (;;) {
    const auto s = t.adapt_cells([&](std::int32_t b, int, int j) {
      return t.level(b) < level || (refine(t.y(b, j)) && t.level(b) < fine) ? Decision::refine
                                                                            : Decision::keep;
    });
    if (s.refined == 0) break;
  }
  // the exact profile
  std::vector<double> edges{0.0};
  for (const double y : bounds) edges.push_back(y);
  edges.push_back(1.0);
  double resistance = 0.0;
  for (std::size_t k = 0; k < etas.size(); ++k) resistance += (edges[k + 1] - edges[k]) / etas[k];
  const double stress = 1.0 / resistance;
  // a cell's eta: the harmonic mean of the layers over its height (the shear stress is the
  // same in every layer, so this is the cell's exact effective viscosity)
  auto cell_eta = [&](double y, double h) {
    double inverse = 0.0;
    for (std::size_t k = 0; k < etas.size(); ++k) {
      const double overlap =
          std::max(0.0, std::min(y + 0.5 * h, edges[k + 1]) - std::max(y - 0.5 * h, edges[k]));
      inverse += overlap / h / etas[k];
    }
    return 1.0 / inverse;
  };
  auto exact = [&](double y) {
    double u = 0.0;
    std::size_t k = 0;
    for (; k + 1 < etas.size() && y > edges[k + 1]; ++k) u += (edges[k + 1] - edges[k]) * stress / etas[k];
    return u + (y - edges[k]) * stress / etas[k];
  };
  // a cell an interface cuts (where the exact profile has its kink: a cell value and the
  // centre's exact value differ there by the kink's offset, O(h) with a coefficient that
  // depends on where in the cell it falls)
  auto cut = [&](double y, double h) {
    for (const double yb : bounds)
      if (std::abs(y - yb) < 0.5 * h) return true;
    return false;
  };
  auto u = t.add_vector("u");
  auto b = t.add_vector("b");
  auto e = t.add_scalar("eta");
  for (const auto blk : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) t.at(e, blk, i, j) = cell_eta(t.y(blk, j), t.h(blk));
  t.set_bc(u.x, Side::bottom, qf::dirichlet(0.0));
  t.set_bc(u.x, Side::top, qf::dirichlet(1.0));
  t.set_bc(u.y, Side::bottom, qf::dirichlet(0.0));
  t.set_bc(u.y, Side::top, qf::dirichlet(0.0));
  qf::Viscosity viscosity(t, u, b, e);
  qf::MGParams params;
  params.galerkin = true;
  params.tolerance = 1e-10;
  params.max_cycles = 40;
  st = viscosity.solve_bicgstab(params);
  CouetteErrors err;
  for (const auto blk : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) {
        const double ee =
            std::max(std::abs(t.at(u.x, blk, i, j) - exact(t.y(blk, j))), std::abs(t.at(u.y, blk, i, j)));
        err.l1 += ee * t.h(blk) * t.h(blk);
        if (!cut(t.y(blk, j), t.h(blk))) err.max_uncut = std::max(err.max_uncut, ee);
      }
  return err;
}
} // namespace

TEST(Viscosity, LayeredCouetteWithInterfacesOnFacesIsExact) {
  // layers of eta 1e-2, 1e4, 1 (a contrast of 1e6) with their interfaces on cell faces, a
  // uniform level-6 tree and one two levels finer within 0.1 of the interfaces: the harmonic
  // face and vertex viscosities carry the shear stress across exactly, so the
  // piecewise-linear profile is the discrete solution: error below 1e-6 of the plate speed
  // (measured 5e-10 and 1e-11, the solve's tolerance)
  for (const int fine : {6, 8}) {
    qf::MGStats st;
    const auto err = layered_couette(
        6, fine, {0.25, 0.625}, {1e-2, 1e4, 1.0},
        [](double y) { return std::abs(y - 0.25) < 0.1 || std::abs(y - 0.625) < 0.1; }, st);
    std::printf("levels 6/%d: error %.2e, %d iterations, residual %.2e -> %.2e\n", fine, err.max_uncut,
                st.iterations, st.residual_before, st.residual_after);
    EXPECT_TRUE(st.converged);
    EXPECT_LE(err.max_uncut, 1e-6);
  }
}

TEST(Viscosity, LayeredCouetteWithInterfacesInsideCellsConverges) {
  // the same layers with their interfaces inside cells (0.3 and 0.6), each cell's eta the
  // harmonic mean over its height; the soft bottom layer two levels finer than the rest, so
  // that a resolution jump lies at the first interface; all levels raised together. Off the
  // cut cells the profile is exact to the solve's tolerance (below 1e-7); over all cells the
  // L1 error converges at first order or better (the cut cells' kink, O(h) in O(h) of the
  // height: measured orders 2.7 and 1.3)
  double previous = 0.0;
  for (int level = 5; level <= 7; ++level) {
    qf::MGStats st;
    const auto err = layered_couette(
        level, level + 2, {0.3, 0.6}, {1e-2, 1e4, 1.0}, [](double y) { return y < 0.3; }, st);
    std::printf("levels %d/%d: L1 error %.3e, off the cut cells %.2e, %d iterations\n", level, level + 2,
                err.l1, err.max_uncut, st.iterations);
    EXPECT_TRUE(st.converged);
    EXPECT_LE(err.max_uncut, 1e-7);
    if (previous > 0) {
      EXPECT_GE(std::log2(previous / err.l1), 1.0) << "level " << level;
    }
    previous = err.l1;
  }
}

TEST(Viscosity, RelaxationSolvesTheEquationsTheOperatorApplies) {
  // The leaves' sweep (relax_row) gathers each row's fixed part ahead of the cell-by-cell
  // pass, its weights written apart from the stresses apply() takes: a random correction
  // whose residual is the operator applied to it must not move (fixed_point.hpp). On a
  // uniform tree (level 7), where apply()'s flux form and the relaxation's equations are one
  // operator (at resolution jumps they differ by design: the leaf tiling's synchronised
  // faces against each cut's own ghosts): the stiff layer at 1e4, walls on all sides, both
  // components coupled. Measured 5.6e-16; one weight of the cross coupling with a wrong
  // sign moved it by 0.33.
  auto p = jump_problem(1e4, 1.0, layer, 7);
  const double moved = relaxation_moves_its_fixed_point(*p.viscosity);
  std::printf("the fixed point moved by %.2e of its size\n", moved);
  EXPECT_LE(moved, 1e-12);
}

namespace {

/// The stiff layer at 1e4, whose jump of eta crosses the resolution jumps, solved by
/// Galerkin BiCGStab to 1e-8 relative with every relaxation of the sawtooth and with the
/// cycle `thin` makes: both converge, to the same velocity within 1e-9 of its maximum, in
/// about as many iterations, and the option changes the cycle.
void expect_same_solution_with_fewer_relaxations(const std::function<void(qf::MGParams&)>& thin,
                                                 const char* what) {
  qf::MGParams params;
  params.galerkin = true;
  params.tolerance = 1e-8;
  params.max_cycles = 60;
  auto a = jump_problem(1e4, 1.0, layer);
  auto b = jump_problem(1e4, 1.0, layer);
  const auto sa = a.viscosity->solve_bicgstab(params);
  thin(params);
  const auto sb = b.viscosity->solve_bicgstab(params);
  ASSERT_TRUE(sa.converged);
  ASSERT_TRUE(sb.converged);
  const auto [diff, scale] = largest_difference(a, b);
  std::printf("iterations %d (every relaxation) and %d (%s), residuals %.2e and %.2e of %.2e; "
              "largest difference %.2e of %.2e\n",
              sa.iterations, sb.iterations, what, sa.residual_after, sb.residual_after, sa.residual_before,
              diff, scale);
  EXPECT_LE(diff, 1e-9 * scale);
  EXPECT_LE(sb.iterations, sa.iterations + 4);
  EXPECT_NE(sa.residual_after, sb.residual_after) << "the option changed nothing in the cycle";
}

} // namespace

TEST(Viscosity, CoarserLeavesRelaxedOncePerLevelReachTheSameSolution) {
  // The sawtooth relaxes the leaves coarser than a level again at that level; relaxing them
  // at the first of its relaxations only (MGParams::coarser_leaf_relaxations, as the silo
  // does) is still a preconditioner of the same operator.
  expect_same_solution_with_fewer_relaxations([](qf::MGParams& p) { p.coarser_leaf_relaxations = 1; },
                                              "coarser leaves once a level");
}

TEST(Viscosity, RefinedBlocksRelaxedTwicePerLevelReachTheSameSolution) {
  // On Galerkin levels the refined blocks relax on their stored stencils, 100 coefficients a
  // cell; relaxing them at the first 2 of a level's 4 relaxations only
  // (MGParams::refined_relaxations, as the silo does) is still a preconditioner of the same
  // operator.
  expect_same_solution_with_fewer_relaxations([](qf::MGParams& p) { p.refined_relaxations = 2; },
                                              "refined blocks twice a level");
}
