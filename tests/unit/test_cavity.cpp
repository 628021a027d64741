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
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#ifndef QF_REFERENCE_DIR
#error "QF_REFERENCE_DIR: the folder of the reference data"
#endif

namespace {

using qf::Side;

/// (position, value at Re = 100) rows of a Ghia table, the walls' rows left out
std::vector<std::pair<double, double>> ghia(const std::string& file) {
  std::ifstream in(std::string(QF_REFERENCE_DIR) + "/" + file);
  EXPECT_TRUE(in) << file;
  std::vector<std::pair<double, double>> rows;
  std::string line;
  std::getline(in, line); // source
  std::getline(in, line); // header
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    double pos, re100, re1000;
    char comma;
    ss >> pos >> comma >> re100 >> comma >> re1000;
    if (pos > 0.0 && pos < 1.0) rows.push_back({pos, re100});
  }
  return rows;
}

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
  // steady: the largest change of u per unit time below 1e-5 (measured: 1255 steps, t = 17.5)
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
  // a centreline value: the two cells beside the line, linear between cell centres along it
  auto sample = [&](qf::Scalar f, bool vertical_line, double along) {
    double sum = 0.0;
    for (const auto b : t.leaves())
      for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 8; ++i) {
          const double across = vertical_line ? t.x(b, i) : t.y(b, j),
                       at = vertical_line ? t.y(b, j) : t.x(b, i);
          if (std::abs(across - 0.5) < 0.5 * h + 1e-12 && std::abs(at - along) < h)
            sum += (1.0 - std::abs(at - along) / h) * t.at(f, b, i, j);
        }
    return 0.5 * sum;
  };
  double worst_u = 0.0, worst_v = 0.0;
  for (const auto& [y, ref] : ghia("ghia1982-u-centerline.csv"))
    worst_u = std::max(worst_u, std::abs(sample(ns.u.x, true, y) - ref));
  for (const auto& [x, ref] : ghia("ghia1982-v-centerline.csv"))
    worst_v = std::max(worst_v, std::abs(sample(ns.u.y, false, x) - ref));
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
  const std::string ref = QF_REFERENCE_DIR;
  const double du = cavity::deviation(r.u_line, cavity::ghia(ref + "/ghia1982-u-centerline.csv", 100.0));
  const double dv = cavity::deviation(r.v_line, cavity::ghia(ref + "/ghia1982-v-centerline.csv", 100.0));
  std::printf("%ld steps, %.0f leaves on average; deviation u %.4f, v %.4f; psi_min %.6f\n", r.steps,
              r.mean_leaves, du, dv, r.psi_min);
  EXPECT_LE(du, 0.01);
  EXPECT_LE(dv, 0.01);
  EXPECT_NEAR(r.psi_min, -0.103423, 0.01 * 0.103423);
  EXPECT_LE(r.mean_leaves, 0.6 * 64 * 64);
}
