// A manufactured steady Navier-Stokes flow with a viscosity varying tenfold in x and y, in
// the unit box with no-slip walls, time-stepped to its steady state with qf::NavierStokes
// (the forcing added by an advection-stage hook):
//     psi = A sin^2(pi x) sin^2(pi y):  u = A pi sin^2(pi x) sin(2 pi y),
//                                       v = -A pi sin(2 pi x) sin^2(pi y)     (0 on the walls)
//     p = P cos(pi x) cos(pi y),        eta = 1 + 4.5 (1 - cos(pi x) cos(pi y))  (1 to 10)
//     f = u.grad u + grad p - div(2 eta D(u))                                    (rho = 1)
// Asserted: the hand-written forcing matches central differences of the stresses; the
// steady velocity error (max and L2 norms) is second order (2 +- 0.2) from 16^2 to 32^2 to
// 64^2 at a fixed dt; every pressure and viscous solve converged. (The pressure error is
// printed, not asserted.)
//
// Why this case needs the full operator: for div u = 0,
//     div(2 eta D(u)) = div(eta grad u) + (grad u)^T grad eta,
// and the last term (the cross terms' contribution) is zero only where grad eta is. Here eta
// varies in both x and y and the term is 22% of the viscous force at its largest: an operator
// without the cross terms (div(eta grad u) per component) solves another problem and would
// converge to another u.
#include <quadflow/ns/navier_stokes.hpp>

#include "refine.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>

namespace {

using qf::Side;

constexpr double pi = M_PI;
constexpr double A = 0.01; ///< velocity amplitude: a Stokes-like flow (Re about 0.03)
constexpr double P = 0.05; ///< pressure amplitude

double eta_exact(double x, double y) { return 1.0 + 4.5 * (1.0 - std::cos(pi * x) * std::cos(pi * y)); }

struct Exact {
  double u, v, p;
  double fx, fy;           ///< the forcing
  double visc_x, visc_y;   ///< div(2 eta D(u))
  double cross_x, cross_y; ///< (grad u)^T grad eta, the part a componentwise operator misses
};

/// the exact fields and the forcing, derivatives written out by hand
Exact exact(double x, double y) {
  const double sx = std::sin(pi * x), cx = std::cos(pi * x), sy = std::sin(pi * y), cy = std::cos(pi * y);
  const double s2x = std::sin(2 * pi * x), c2x = std::cos(2 * pi * x), s2y = std::sin(2 * pi * y),
               c2y = std::cos(2 * pi * y);
  const double p2 = pi * pi, p3 = p2 * pi;
  Exact e;
  e.u = A * pi * sx * sx * s2y;
  e.v = -A * pi * s2x * sy * sy;
  e.p = P * cx * cy;
  const double ux = A * p2 * s2x * s2y, uy = 2 * A * p2 * sx * sx * c2y;
  const double vx = -2 * A * p2 * c2x * sy * sy, vy = -ux;
  const double uxx = 2 * A * p3 * c2x * s2y, uyy = -4 * A * p3 * sx * sx * s2y, uxy = 2 * A * p3 * s2x * c2y;
  const double vxx = 4 * A * p3 * s2x * sy * sy, vyy = -2 * A * p3 * s2x * c2y, vxy = -2 * A * p3 * c2x * s2y;
  const double eta = eta_exact(x, y), ex = 4.5 * pi * sx * cy, ey = 4.5 * pi * cx * sy;
  const double shear = uy + vx, shear_x = uxy + vxx, shear_y = uyy + vxy; // tau_xy = eta shear
  e.visc_x = 2 * (ex * ux + eta * uxx) + ey * shear + eta * shear_y;
  e.visc_y = ex * shear + eta * shear_x + 2 * (ey * vy + eta * vyy);
  e.cross_x = ux * ex + vx * ey;
  e.cross_y = uy * ex + vy * ey;
  const double px = -P * pi * sx * cy, py = -P * pi * cx * sy;
  e.fx = e.u * ux + e.v * uy + px - e.visc_x;
  e.fy = e.u * vx + e.v * vy + py - e.visc_y;
  return e;
}

/// The forcing by central differences of the analytic u, p and eta and of the stresses made
/// of them (for checking the hand-written derivatives)
std::pair<double, double> forcing_by_differences(double x, double y) {
  using Fn = std::function<double(double, double)>;
  constexpr double d = 1e-4;
  const Fn U = [](double a, double b) { return exact(a, b).u; };
  const Fn V = [](double a, double b) { return exact(a, b).v; };
  const Fn p = [](double a, double b) { return exact(a, b).p; };
  const auto dx = [&](const Fn& f, double a, double b) { return (f(a + d, b) - f(a - d, b)) / (2 * d); };
  const auto dy = [&](const Fn& f, double a, double b) { return (f(a, b + d) - f(a, b - d)) / (2 * d); };
  const Fn sxx = [&](double a, double b) { return 2 * eta_exact(a, b) * dx(U, a, b); };
  const Fn syy = [&](double a, double b) { return 2 * eta_exact(a, b) * dy(V, a, b); };
  const Fn sxy = [&](double a, double b) { return eta_exact(a, b) * (dy(U, a, b) + dx(V, a, b)); };
  const double u = U(x, y), v = V(x, y);
  return {u * dx(U, x, y) + v * dy(U, x, y) + dx(p, x, y) - dx(sxx, x, y) - dy(sxy, x, y),
          u * dx(V, x, y) + v * dy(V, x, y) + dy(p, x, y) - dx(sxy, x, y) - dy(syy, x, y)};
}

struct Steady {
  double max_error = 0.0, l2_error = 0.0, p_error = 0.0;
  long steps = 0;
  double change = 0.0;    ///< the last step's max |u^{n+1} - u^n| / dt
  bool converged = true;  ///< every solve, at its first attempt (none retried)
  int max_iterations = 0; ///< of a viscous solve
  double seconds = 0.0;
};

/// The steady state on a uniform 2^level grid with the time step dt.
Steady manufactured(int level, double dt, double steady_tol) {
  const auto start = std::chrono::steady_clock::now();
  qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 1, 1}, {8, level});
  refine(t, level, level, [](double, double) { return false; });
  qf::NSParams params;
  params.dt_max = dt;
  qf::NavierStokes ns(t, params);
  for (auto side : {Side::left, Side::right, Side::bottom, Side::top}) {
    t.set_bc(ns.u.x, side, qf::dirichlet(0.0));
    t.set_bc(ns.u.y, side, qf::dirichlet(0.0));
    t.set_bc(ns.p, side, qf::neumann(0.0));
    // eta's default Neumann condition (ghost = interior) is exact to second order: its
    // normal derivative is zero on the walls
  }
  const qf::Vector f = t.add_vector("forcing");
  for (const auto b : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) {
        const double x = t.x(b, i), y = t.y(b, j);
        const Exact e = exact(x, y);
        t.at(ns.eta, b, i, j) = eta_exact(x, y);
        t.at(f.x, b, i, j) = e.fx;
        t.at(f.y, b, i, j) = e.fy;
      }
  ns.add_hook(qf::Stage::advection, "forcing", [&](qf::NavierStokes& n) {
    for (const auto b : t.leaves())
      for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 8; ++i) {
          t.at(n.u.x, b, i, j) += n.dt() * t.at(f.x, b, i, j);
          t.at(n.u.y, b, i, j) += n.dt() * t.at(f.y, b, i, j);
        }
  });
  ns.refresh();
  Steady s;
  qf::Array ux, uy;
  s.change = 1e30;
  while (s.change > steady_tol && ns.steps() < 2000) {
    ux = t.data(ns.u.x);
    uy = t.data(ns.u.y);
    const auto st = ns.step();
    const bool ok =
        st.pressure.converged && st.viscous.converged && !st.pressure_retried && !st.viscous_retried;
    if (!ok && s.converged)
      std::printf("  step %ld: pressure %d (retried %d, %d cycles, %.2e -> %.2e), viscous %d (retried %d, %d "
                  "it, %.2e -> "
                  "%.2e)\n",
                  ns.steps(), st.pressure.converged, st.pressure_retried, st.pressure.cycles,
                  st.pressure.residual_before, st.pressure.residual_after, st.viscous.converged,
                  st.viscous_retried, st.viscous.iterations, st.viscous.residual_before,
                  st.viscous.residual_after);
    s.converged = s.converged && ok;
    s.max_iterations = std::max(s.max_iterations, st.viscous.iterations);
    double change = 0.0;
    for (std::size_t k = 0; k < ux.size(); ++k)
      change = std::max({change, std::abs(t.data(ns.u.x)[k] - ux[k]), std::abs(t.data(ns.u.y)[k] - uy[k])});
    s.change = change / st.dt;
  }
  s.steps = ns.steps();
  double sum = 0.0, pmean = 0.0, n = 0.0;
  for (const auto b : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) pmean += t.at(ns.p, b, i, j), n += 1.0;
  pmean /= n;
  for (const auto b : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) {
        const Exact e = exact(t.x(b, i), t.y(b, j));
        const double du = t.at(ns.u.x, b, i, j) - e.u, dv = t.at(ns.u.y, b, i, j) - e.v;
        s.max_error = std::max({s.max_error, std::abs(du), std::abs(dv)});
        sum += du * du + dv * dv;
        s.p_error = std::max(s.p_error, std::abs(t.at(ns.p, b, i, j) - pmean - e.p));
      }
  s.l2_error = std::sqrt(sum / n);
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return s;
}

} // namespace

TEST(ViscousManufactured, ForcingMatchesTheStressesItIsMadeOf) {
  // the hand-written forcing against central differences (step 1e-4) of the analytic u, p,
  // eta and of the stresses, on an 11 x 11 lattice: measured 1.5e-7 of the largest forcing
  // (the differences' own truncation error; a wrong term would be O(1) of it). And the
  // share of (grad u)^T grad eta in the viscous force, which makes the case need the full
  // operator: measured 0.22 (a property of the exact solution, asserted >= 0.1)
  double worst = 0.0, forcing = 0.0, viscous = 0.0, cross = 0.0;
  for (int j = 0; j <= 10; ++j)
    for (int i = 0; i <= 10; ++i) {
      const double x = 0.05 + 0.09 * i, y = 0.05 + 0.09 * j;
      const Exact e = exact(x, y);
      const auto [fx, fy] = forcing_by_differences(x, y);
      worst = std::max({worst, std::abs(fx - e.fx), std::abs(fy - e.fy)});
      forcing = std::max({forcing, std::abs(e.fx), std::abs(e.fy)});
      viscous = std::max({viscous, std::abs(e.visc_x), std::abs(e.visc_y)});
      cross = std::max({cross, std::abs(e.cross_x), std::abs(e.cross_y)});
    }
  std::printf("largest forcing %.3e, hand-written minus differenced %.2e (relative %.1e); largest viscous "
              "force %.3e, largest (grad u)^T grad eta %.3e (%.2f of it)\n",
              forcing, worst, worst / forcing, viscous, cross, cross / viscous);
  EXPECT_LE(worst, 1e-6 * forcing);
  EXPECT_GE(cross, 0.1 * viscous);
}

TEST(ViscousManufactured, SteadyVelocityIsSecondOrder) {
  // dt = 0.002 at every resolution: the approximate projection's steady state depends on dt
  // (there, div of the cell velocity's face mean is dt times the difference of the compact
  // and the wide pressure Laplacians), so dt is held fixed and the error is the grid's
  // (measured at 16^2: max error 4.96e-4, 5.07e-4, 5.52e-4, 7.89e-4 for dt = 0.002, 0.01,
  // 0.05, 1). Steady: max |u^{n+1} - u^n| / dt <= 1e-8, 1e-6 of A per unit time (tighter ones,
  // down to 1e-11, changed no error in its 4th digit). Measured at 16^2, 32^2, 64^2: max error 4.96e-4,
  // 1.24e-4, 3.10e-5 (orders 2.00, 2.00), L2 3.01e-4, 7.55e-5, 1.89e-5 (orders 1.99, 2.00),
  // after 62, 113, 215 steps, at most 3 BiCGStab iterations per viscous solve. The pressure
  // (max error 1.34e-2, 4.50e-3, 1.33e-3 of P = 0.05: orders 1.6, 1.8) is worst in the cells
  // on the walls, where the truncation error of the cell-centred no-slip closure is O(1).
  Steady s[3];
  for (int k = 0; k < 3; ++k) {
    s[k] = manufactured(4 + k, 0.002, 1e-8);
    std::printf("%2d^2: velocity error max %.3e, L2 %.3e; pressure max %.3e; %ld steps (last change %.1e), "
                "at most %d BiCGStab iterations, %.2f s\n",
                8 << (k + 1), s[k].max_error, s[k].l2_error, s[k].p_error, s[k].steps, s[k].change,
                s[k].max_iterations, s[k].seconds);
    EXPECT_TRUE(s[k].converged) << "level " << 4 + k;
    EXPECT_LE(s[k].change, 1e-8) << "level " << 4 + k << ": no steady state within the step cap";
  }
  for (int k = 0; k < 2; ++k) {
    const double max_order = std::log2(s[k].max_error / s[k + 1].max_error),
                 l2_order = std::log2(s[k].l2_error / s[k + 1].l2_error);
    std::printf("orders %d -> %d: max %.3f, L2 %.3f\n", 8 << (k + 1), 8 << (k + 2), max_order, l2_order);
    EXPECT_NEAR(max_order, 2.0, 0.2);
    EXPECT_NEAR(l2_order, 2.0, 0.2);
  }
}
