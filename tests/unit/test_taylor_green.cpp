// The Taylor-Green vortex in the doubly periodic unit box (nu = 0.01, to t = 0.2): the
// Navier-Stokes step's convergence in space at a small fixed time step, and in time at a
// fixed grid.
//     u = -cos(2 pi x) sin(2 pi y) F(t),  v = sin(2 pi x) cos(2 pi y) F(t),  F = exp(-8 pi^2 nu t)
#include <quadflow/ns/navier_stokes.hpp>

#include "refine.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

namespace {

constexpr double pi = M_PI, nu = 0.01, T = 0.2;

/// the max error of (u, v) at t = T on a uniform 2^level grid with the time step dt; the
/// leaf values of u and v at T into `field` if given
double taylor_green(int level, double dt, std::vector<double>* field = nullptr) {
  qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 1, 1, true, true}, {8, level});
  refine(t, level, level, [](double, double) { return false; });
  qf::NSParams params;
  params.dt_max = dt;
  params.growth = 10.0;
  qf::NavierStokes ns(t, params);
  std::fill(t.data(ns.eta).begin(), t.data(ns.eta).end(), nu);
  const auto decay = [](double time) { return std::exp(-8 * pi * pi * nu * time); };
  for (const auto b : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) {
        t.at(ns.u.x, b, i, j) = -std::cos(2 * pi * t.x(b, i)) * std::sin(2 * pi * t.y(b, j));
        t.at(ns.u.y, b, i, j) = std::sin(2 * pi * t.x(b, i)) * std::cos(2 * pi * t.y(b, j));
      }
  ns.refresh();
  while (ns.time() < T - 1e-12) ns.step();
  EXPECT_NEAR(ns.time(), T, 1e-9);
  double err = 0.0;
  const double F = decay(ns.time());
  for (const auto b : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) {
        const double x = t.x(b, i), y = t.y(b, j);
        if (field) field->insert(field->end(), {t.at(ns.u.x, b, i, j), t.at(ns.u.y, b, i, j)});
        err =
            std::max({err, std::abs(t.at(ns.u.x, b, i, j) + std::cos(2 * pi * x) * std::sin(2 * pi * y) * F),
                      std::abs(t.at(ns.u.y, b, i, j) - std::sin(2 * pi * x) * std::cos(2 * pi * y) * F)});
      }
  return err;
}

} // namespace

TEST(TaylorGreen, SecondOrderInSpace) {
  // dt = 2e-4 (1000 steps), small enough that the time error is below the spatial one at
  // 32^2 and 64^2: measured 1.64e-3 and 4.2e-4, order 1.96
  const double coarse = taylor_green(5, 2e-4), fine = taylor_green(6, 2e-4);
  const double order = std::log2(coarse / fine);
  std::printf("space: errors %.3e, %.3e, order %.2f\n", coarse, fine, order);
  EXPECT_NEAR(order, 2.0, 0.2);
}

TEST(TaylorGreen, FirstOrderInTime) {
  // 64^2, dt = 4e-3, 2e-3 and 1e-3: backward Euler for the viscous term and the projection's
  // splitting make the step first order in time. Measured on the differences between
  // successive runs (which the spatial error, the same in all three, drops out of):
  // 2.66e-3 and 1.34e-3, order 0.99; against the exact solution the errors 5.51e-3 and
  // 2.88e-3 carry the spatial 4.2e-4 too
  std::vector<double> large, middle, small;
  taylor_green(6, 4e-3, &large);
  taylor_green(6, 2e-3, &middle);
  taylor_green(6, 1e-3, &small);
  double first = 0.0, second = 0.0;
  for (std::size_t k = 0; k < large.size(); ++k) {
    first = std::max(first, std::abs(large[k] - middle[k]));
    second = std::max(second, std::abs(middle[k] - small[k]));
  }
  const double order = std::log2(first / second);
  std::printf("time: differences %.3e, %.3e, order %.2f\n", first, second, order);
  EXPECT_NEAR(order, 1.0, 0.1);
}
