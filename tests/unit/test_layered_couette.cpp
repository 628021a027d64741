// Layered plane Couette flow: a channel periodic in x between a plate at rest (y = 0) and a
// plate sliding at U = 1 (y = 1), filled with three horizontal layers of viscosities 1, 1e6
// and 1 (rho = 1), time-stepped with qf::NavierStokes (default parameters) to its steady
// state from the single-fluid profile u = U y.
// Exact: the shear stress is uniform, tau = U / R(1) with R(y) = int_0^y dy' / eta(y'), and
// u(y) = tau R(y): piecewise linear, slope tau / eta_k in layer k; v = 0, p uniform.
// Asserted: (a) interfaces on cell faces (uniform 32^2 tree): the steady profile is the exact
// one to 1e-6 U and every solve converged; (b) interfaces cutting cells, a band around one of
// them refined one level further (its resolution jumps lie inside the stiff layer, at 64^2
// also in the soft bottom layer): the max error converges at first order or better over base grids
// 16^2, 32^2 and 64^2, |u| never exceeds U (the maximum principle of the steady and the
// start-up problem), every solve converged.
//
// The cells' viscosity is the harmonic mean of eta over the cell, 1 / eta_c = (R(y + h/2) -
// R(y - h/2)) / h: the layers are resistances in series for the shear stress, so with the
// solver's harmonic face and vertex means (solvers/viscosity.hpp) the discrete wall-to-wall
// resistance is R(1) exactly, tau is exact, and the error is confined to the cut cells:
// tau h min(theta, 1 - theta) |1/eta_a - 1/eta_b| / 2 in a cell a fraction theta of which is
// in the layer below (theta = 1/3 or 2/3 at every level here, the interfaces being at 1/3 and
// 2/3), exactly first order. The arithmetic mean makes a cut cell as stiff as its stiff part
// and shifts tau itself by O(h) (measured: max errors 2.97e-2, 1.95e-2, 7.72e-3 for (b),
// orders 0.6 and 1.3, against 1.56e-2, 7.81e-3, 3.91e-3 with the harmonic mean).
#include <quadflow/ns/navier_stokes.hpp>

#include "refine.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

namespace {

using qf::Side;

constexpr double U = 1.0;

struct Layer {
  double top, eta; ///< the layer spans (previous top, top)
};

/// R(y) = int_0^y dy' / eta
double resistance(const std::vector<Layer>& layers, double y) {
  double r = 0.0, bottom = 0.0;
  for (const auto& l : layers) {
    r += (std::clamp(y, bottom, l.top) - bottom) / l.eta;
    bottom = l.top;
  }
  return r;
}

struct Result {
  double max_error = 0.0, tau = 0.0;
  double largest_u = 0.0, largest_v = 0.0; ///< over every step
  long steps = 0;
  double change = 0.0;                                      ///< the last step's max |u^{n+1} - u^n| / dt
  bool viscous_converged = true, pressure_converged = true; ///< every solve, at its first attempt
  int max_iterations = 0;                                   ///< of a viscous solve
  double seconds = 0.0;
};

/// The steady layered Couette flow on a tree refined to `base`, and to `fine` where a cell
/// centre is within `band` of y = band_at; run until max |u^{n+1} - u^n| / dt <= steady_tol.
Result couette(const std::vector<Layer>& layers, int base, int fine, double band_at, double band,
               double steady_tol, long max_steps) {
  const auto start = std::chrono::steady_clock::now();
  qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 1, 1, true, false}, {8, fine});
  refine(t, base, fine, [&](double, double y) { return std::abs(y - band_at) < band; });
  qf::NSParams params;
  params.dt_max = 0.5 / (1 << fine); // the CFL limit of U on the finest cells: a constant step
  // Steady means max |u^{n+1} - u^n| / dt <= steady_tol (1e-8): the viscous solves must
  // leave velocity errors below that, not the default 1e-6 U. With 1e-6, at 64^2 the
  // change fell to 1e-7 and then burst to 1e-6 .. 1e-5 every 150 steps or so (a solve that
  // starts once the drift passes its tolerance), and whether a step under 1e-8 came up in
  // 1000 was a matter of round-off.
  params.viscous.tolerance = 1e-8;
  qf::NavierStokes ns(t, params);
  t.set_bc(ns.u.x, Side::bottom, qf::dirichlet(0.0));
  t.set_bc(ns.u.x, Side::top, qf::dirichlet(U));
  for (auto side : {Side::bottom, Side::top}) {
    t.set_bc(ns.u.y, side, qf::dirichlet(0.0));
    t.set_bc(ns.p, side, qf::neumann(0.0));
  }
  Result r;
  r.tau = U / resistance(layers, 1.0);
  for (const auto b : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) {
        const double y = t.y(b, j), h = t.h(b);
        t.at(ns.eta, b, i, j) = h / (resistance(layers, y + 0.5 * h) - resistance(layers, y - 0.5 * h));
        t.at(ns.u.x, b, i, j) = U * y;
      }
  ns.refresh();
  qf::Array previous;
  r.change = 1e30;
  while (r.change > steady_tol && ns.steps() < max_steps) {
    previous = t.data(ns.u.x);
    const auto st = ns.step();
    const bool viscous_ok = st.viscous.converged && !st.viscous_retried,
               pressure_ok = st.pressure.converged && !st.pressure_retried;
    if (!(viscous_ok && pressure_ok) && r.viscous_converged && r.pressure_converged)
      std::printf("  step %ld: pressure %d (retried %d, %d cycles, %.2e -> %.2e), viscous %d (retried %d, %d "
                  "it, %.2e -> "
                  "%.2e)\n",
                  ns.steps(), st.pressure.converged, st.pressure_retried, st.pressure.cycles,
                  st.pressure.residual_before, st.pressure.residual_after, st.viscous.converged,
                  st.viscous_retried, st.viscous.iterations, st.viscous.residual_before,
                  st.viscous.residual_after);
    r.viscous_converged = r.viscous_converged && viscous_ok;
    r.pressure_converged = r.pressure_converged && pressure_ok;
    r.max_iterations = std::max(r.max_iterations, st.viscous.iterations);
    double change = 0.0;
    for (std::size_t k = 0; k < previous.size(); ++k)
      change = std::max(change, std::abs(t.data(ns.u.x)[k] - previous[k]));
    r.change = change / st.dt;
    for (const auto b : t.leaves())
      for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 8; ++i) {
          r.largest_u = std::max(r.largest_u, std::abs(t.at(ns.u.x, b, i, j)));
          r.largest_v = std::max(r.largest_v, std::abs(t.at(ns.u.y, b, i, j)));
        }
  }
  r.steps = ns.steps();
  for (const auto b : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i)
        r.max_error =
            std::max({r.max_error, std::abs(t.at(ns.u.x, b, i, j) - r.tau * resistance(layers, t.y(b, j))),
                      std::abs(t.at(ns.u.y, b, i, j))});
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

void print(const char* what, const Result& r) {
  std::printf("%s: max error %.3e (tau %.7f), largest |u| %.6f, |v| %.1e; %ld steps (last change %.1e), "
              "viscous solves converged %d (at most %d iterations), pressure %d; %.2f s\n",
              what, r.max_error, r.tau, r.largest_u, r.largest_v, r.steps, r.change, r.viscous_converged,
              r.max_iterations, r.pressure_converged, r.seconds);
}

} // namespace

TEST(LayeredCouette, InterfacesOnFacesGiveTheExactProfile) {
  // interfaces at y = 1/4 and 5/8, faces of the 32^2 grid: the harmonic face viscosity
  // carries the stress exactly, so the discrete steady state is the exact profile. Steady:
  // max |u^{n+1} - u^n| / dt <= 1e-8. Measured: max error 6.8e-10 U after 114 steps, 5
  // BiCGStab iterations at most (3.1e-9 with the viscous tolerance in velocity units);
  // 1e-6 U, the bound asserted, is far above round-off and solver tolerance alike.
  const std::vector<Layer> layers{{0.25, 1.0}, {0.625, 1e6}, {1.0, 1.0}};
  const Result r = couette(layers, 5, 5, 0.0, -1.0, 1e-8, 1000);
  print("32^2, interfaces on faces", r);
  EXPECT_LE(r.change, 1e-8) << "no steady state within 1000 steps";
  EXPECT_LE(r.max_error, 1e-6 * U);
  EXPECT_TRUE(r.viscous_converged);
  EXPECT_TRUE(r.pressure_converged);
}

TEST(LayeredCouette, CutInterfacesAcrossAResolutionJumpConvergeAtFirstOrder) {
  // At 64^2 (band 128^2, dt = 1/256) a viscous stopping test relative to the initial
  // residual (dominated by the stiff cells' eta / h^2 terms) let a perturbation grow 12.6% a
  // step: |u| reached 3.56 U. The test in velocity units (NavierStokes::viscous_tolerance)
  // keeps the loop stable.
  //
  // Interfaces at y = 1/3 and 2/3 (theta = 1/3 or 2/3 in every cut cell), the band
  // |y - 1/3| < 0.1 refined one level. Expected max error tau h / 6 in the coarse cut cell at
  // y = 2/3, exactly first order; measured: 1.5625e-2, 7.8125e-3, 3.9063e-3 (orders 1.000, 1.000) after 93,
  // 159 and 270 steps (3.2 s in all), at most 10 BiCGStab iterations, largest |u| 0.992 U, |v| 2e-9. Order >=
  // 0.9: the error is the cut cells' alone, exactly proportional to h.
  const std::vector<Layer> layers{{1.0 / 3, 1.0}, {2.0 / 3, 1e6}, {1.0, 1.0}};
  double error[3];
  for (int k = 0; k < 3; ++k) {
    const int base = 4 + k;
    const Result r = couette(layers, base, base + 1, 1.0 / 3, 0.1, 1e-8, 1000);
    char what[64];
    std::snprintf(what, sizeof what, "base %d^2, band %d^2", 8 << (k + 1), 8 << (k + 2));
    print(what, r);
    EXPECT_LE(r.change, 1e-8) << what << ": no steady state within 1000 steps";
    EXPECT_LE(r.largest_u, U * (1.0 + 1e-9)) << what;
    EXPECT_TRUE(r.viscous_converged) << what;
    EXPECT_TRUE(r.pressure_converged) << what;
    error[k] = r.max_error;
  }
  for (int k = 0; k < 2; ++k) {
    const double order = std::log2(error[k] / error[k + 1]);
    std::printf("order %d -> %d: %.3f\n", 8 << (k + 1), 8 << (k + 2), order);
    EXPECT_GE(order, 0.9);
  }
}
