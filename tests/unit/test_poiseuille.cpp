// The start-up of plane Poiseuille flow: a channel periodic in x between no-slip walls at
// y = 0 and y = 1, fluid at rest at t = 0 (rho = 1, eta = nu = 1), driven by the constant
// body acceleration ax = G = 1 (NSParams::ax) from t = 0:
//     u(y, t) = G / (2 nu) y (1 - y) - sum_{n odd} 4 G / (nu (n pi)^3) sin(n pi y) exp(-nu (n pi)^2 t)
// (the sum is the sine series of the steady parabola, so u(y, 0) = 0), v = 0, p uniform.
// Asserted: the error at t = 1/16 is second order in space, 2 +- 0.2, from 16 to 32 to 64
// cells across with dt = h^2 (time and space errors both O(h^2)); the steady profile at
// 32 cells across is within 2e-3 of the centreline velocity G / (8 nu); every solve converged.
#include <quadflow/ns/navier_stokes.hpp>

#include "refine.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace {

using qf::Side;

constexpr double pi = M_PI, G = 1.0, nu = 1.0;

double exact(double y, double t) {
  double u = G / (2 * nu) * y * (1 - y);
  for (int n = 1; n < 400; n += 2) {
    const double k = n * pi;
    u -= 4 * G / (nu * k * k * k) * std::sin(k * y) * std::exp(-nu * k * k * t);
  }
  return u;
}

struct Flow {
  double error = 0.0; ///< max over the cells of |u - exact| and |v|
  double l2 = 0.0;
  long steps = 0;
  double change = 0.0;
  bool converged = true; ///< every solve, at its first attempt (none retried)
  double seconds = 0.0;
};

/// On a uniform 2^level grid with the step dt: to time T, or (T = 0) to a steady state
Flow poiseuille(int level, double dt, double T, double steady_tol = 0.0) {
  const auto start = std::chrono::steady_clock::now();
  qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 1, 1, true, false}, {8, level});
  refine(t, level, level, [](double, double) { return false; });
  qf::NSParams params;
  params.dt_max = dt;
  params.ax = G;
  qf::NavierStokes ns(t, params);
  for (auto side : {Side::bottom, Side::top}) {
    t.set_bc(ns.u.x, side, qf::dirichlet(0.0));
    t.set_bc(ns.u.y, side, qf::dirichlet(0.0));
    t.set_bc(ns.p, side, qf::neumann(0.0));
  }
  std::fill(t.data(ns.eta).begin(), t.data(ns.eta).end(), nu);
  ns.refresh();
  // the state at t = 0: rest under the body force, p uniform, so g = a - grad p / rho = (G, 0)
  // (g is "of the last step"; the constructor's 0 is a closed box's hydrostatic value, not
  // this channel's: with it the first step adds dt G explicitly, wall cells included, outside
  // the viscous solve, and the orders below were measured 1.81 and 1.96 instead)
  std::fill(t.data(ns.g.x).begin(), t.data(ns.g.x).end(), G);
  Flow r;
  qf::Array previous;
  r.change = 1e30;
  const auto more = [&] {
    return T > 0.0 ? ns.time() < T - 1e-12 : (r.change > steady_tol && ns.steps() < 2000);
  };
  while (more()) {
    previous = t.data(ns.u.x);
    const auto st = ns.step();
    r.converged = r.converged && st.pressure.converged && st.viscous.converged && !st.pressure_retried &&
                  !st.viscous_retried;
    double change = 0.0;
    for (std::size_t k = 0; k < previous.size(); ++k)
      change = std::max(change, std::abs(t.data(ns.u.x)[k] - previous[k]));
    r.change = change / st.dt;
  }
  r.steps = ns.steps();
  const double time = T > 0.0 ? ns.time() : 1e30;
  double sum = 0.0, n = 0.0;
  for (const auto b : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) {
        const double e = t.at(ns.u.x, b, i, j) - exact(t.y(b, j), time);
        r.error = std::max({r.error, std::abs(e), std::abs(t.at(ns.u.y, b, i, j))});
        sum += e * e;
        n += 1.0;
      }
  r.l2 = std::sqrt(sum / n);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

} // namespace

TEST(Poiseuille, StartUpIsSecondOrderInSpace) {
  // errors at t = 1/16 (the slowest mode still exp(-pi^2 / 16) = 54% of its start) with
  // dt = h^2: 16, 64, 256 steps, both the space and the backward-Euler time errors O(h^2).
  // Measured, max norm: 7.65e-4, 1.96e-4, 4.94e-5 (orders 1.96, 1.99); L2 5.09e-4, 1.30e-4,
  // 3.25e-5. (The spatial error alone, dt = 1e-5: max 4.40e-4, 1.16e-4, 2.97e-5, orders 1.92,
  // 1.97.)
  constexpr double T = 1.0 / 16;
  // the series is the steady parabola's: the exact solution starts from rest (truncated at
  // n < 400, measured 3e-8 off it at worst)
  double at_rest = 0.0;
  for (int k = 0; k <= 100; ++k) at_rest = std::max(at_rest, std::abs(exact(0.01 * k, 0.0)));
  std::printf("exact solution at t = 0: largest |u| %.2e\n", at_rest);
  EXPECT_LE(at_rest, 1e-6);
  Flow r[3];
  for (int k = 0; k < 3; ++k) {
    const double h = 1.0 / (16 << k);
    r[k] = poiseuille(4 + k, h * h, T);
    std::printf("%3d cells across, dt = h^2: error at t = %.4f max %.3e, L2 %.3e (%ld steps, %.2f s)\n",
                16 << k, T, r[k].error, r[k].l2, r[k].steps, r[k].seconds);
    EXPECT_TRUE(r[k].converged) << (16 << k) << " cells";
  }
  for (int k = 0; k < 2; ++k) {
    const double order = std::log2(r[k].error / r[k + 1].error);
    std::printf("order %d -> %d: %.3f (L2 %.3f)\n", 16 << k, 32 << k, order,
                std::log2(r[k].l2 / r[k + 1].l2));
    EXPECT_NEAR(order, 2.0, 0.2);
  }
}

TEST(Poiseuille, SteadyProfileAt32Cells) {
  // dt = 0.1 (backward Euler is L-stable; the CFL limit of the centreline velocity 1/8 is
  // 0.125), steady when max |u^{n+1} - u^n| / dt <= 1e-9. The discrete steady state is the
  // parabola shifted by G h^2 / (8 nu) (the 3-point Laplacian is exact on it, the wall's mirror
  // ghost is h^2 / 4 G / nu off), i.e. h^2 = 9.77e-4 of the centreline velocity: measured
  // 9.77e-4 after 32 steps, under the 2e-3 asserted.
  const Flow r = poiseuille(5, 0.1, 0.0, 1e-9);
  const double centreline = G / (8 * nu);
  std::printf("32 cells across, steady: max error %.3e = %.3e of the centreline velocity (%ld steps, last "
              "change %.1e, %.2f s)\n",
              r.error, r.error / centreline, r.steps, r.change, r.seconds);
  EXPECT_LE(r.change, 1e-9) << "no steady state within 2000 steps";
  EXPECT_LE(r.error, 2e-3 * centreline);
  EXPECT_TRUE(r.converged);
}
