// The lid-driven cavity at Re = 100 on a uniform 32^2 tree, run to a steady state with the
// Navier-Stokes step (advection, implicit viscosity, projection): the centreline velocities
// against Ghia, Ghia & Shin (1982), within 0.01 at every tabulated point inside the cavity
// (Ghia's values are themselves good to about 1%); and the cavity program's adaptive run to
// 64^2 as well, on fewer leaves.
#include "../../examples/cavity/cavity_case.hpp"

#include <quadflow/ns/navier_stokes.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#ifndef QF_REFERENCE_DIR
#error "QF_REFERENCE_DIR: the folder of the reference data"
#endif

namespace {

using qf::Side;

} // namespace

TEST(Cavity, Re100AgreesWithGhia) {
  const int level = 5;
  const double h = 1.0 / (1 << level), re = 100.0;
  qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 1, 1}, {8, level});
  for (;;) {
    const auto st = t.adapt_cells([&](std::int32_t b, int, int) {
      return t.level(b) < level ? qf::Decision::refine : qf::Decision::keep;
    });
    if (st.refined == 0) break;
  }
  qf::NSParams params;
  params.cfl = 0.4;
  params.dt_max = 0.5 * h;
  qf::NavierStokes ns(t, params);
  for (auto side : {Side::left, Side::right, Side::bottom}) t.set_bc(ns.u.x, side, qf::dirichlet(0.0));
  t.set_bc(ns.u.x, Side::top, qf::dirichlet(1.0));
  for (auto side : {Side::left, Side::right, Side::bottom, Side::top}) {
    t.set_bc(ns.u.y, side, qf::dirichlet(0.0));
    t.set_bc(ns.p, side, qf::neumann(0.0));
  }
  std::fill(t.data(ns.eta).begin(), t.data(ns.eta).end(), 1.0 / re);
  ns.refresh();
  // steady: the largest change of u per unit time below 1e-5 (measured: 1300 steps, t = 17.5; Ghia within
  // 0.0067 in u, 0.0050 in v)
  qf::Array previous;
  double change = 1.0;
  bool solves_converged = true;
  while (change > 1e-5 && ns.steps() < 5000) {
    previous = t.data(ns.u.x);
    const auto st = ns.step();
    if (!(st.pressure.converged && st.viscous.converged) && solves_converged)
      std::printf("step %ld: pressure %d (%d cycles, %.2e -> %.2e), viscous %d (%d it, %.2e -> %.2e)\n",
                  ns.steps(), st.pressure.converged, st.pressure.cycles, st.pressure.residual_before,
                  st.pressure.residual_after, st.viscous.converged, st.viscous.iterations,
                  st.viscous.residual_before, st.viscous.residual_after);
    solves_converged = solves_converged && st.pressure.converged && st.viscous.converged;
    change = 0.0;
    for (std::size_t k = 0; k < previous.size(); ++k)
      change = std::max(change, std::abs(t.data(ns.u.x)[k] - previous[k]));
    change /= st.dt;
  }
  EXPECT_LE(change, 1e-5);
  EXPECT_TRUE(solves_converged);
  cavity::Result lines;
  lines.u_line = cavity::centreline(t, ns.u.x, true);
  lines.v_line = cavity::centreline(t, ns.u.y, false);
  const auto [worst_u, worst_v] = cavity::ghia_deviation(lines, QF_REFERENCE_DIR, 100.0);
  std::printf("steady after %ld steps (t = %.2f); largest deviation from Ghia: u %.4f, v %.4f\n", ns.steps(),
              ns.time(), worst_u, worst_v);
  EXPECT_LE(worst_u, 0.01);
  EXPECT_LE(worst_v, 0.01);
}

TEST(Cavity, AdaptiveRe100AgreesWithGhiaOnFewerLeaves) {
  // the wavelet criterion on u, tolerance 1e-2, levels 4 to 6, every 5 steps (the cavity
  // program's adaptive run): measured 0.0019 (u) and 0.0067 (v) from Ghia, psi_min
  // -0.102630 (0.8% from Ghia's -0.103423), on 58% of the uniform 64^2 run's leaves
  cavity::Settings s;
  s.re = 100.0;
  s.level = 6;
  s.min_level = 4;
  s.tolerance = 1e-2;
  const auto r = cavity::run(s);
  ASSERT_TRUE(r.steady);
  const auto [du, dv] = cavity::ghia_deviation(r, QF_REFERENCE_DIR, 100.0);
  std::printf("%ld steps, %.0f leaves on average; deviation u %.4f, v %.4f; psi_min %.6f\n", r.steps,
              r.mean_leaves, du, dv, r.psi_min);
  EXPECT_LE(du, 0.01);
  EXPECT_LE(dv, 0.01);
  EXPECT_NEAR(r.psi_min, -0.103423, 0.01 * 0.103423);
  EXPECT_LE(r.mean_leaves, 0.6 * 64 * 64);
}
