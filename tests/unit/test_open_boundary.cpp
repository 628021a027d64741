// The Navier-Stokes step with gravity and open boundaries.
//   Tank: two fluids at rest (rho 1000 below, 1 above, an interface off the cell faces, a
//   band of finer cells across it), under gravity, closed walls: the body force and the
//   pressure gradient balance on the faces, so the velocity stays at the projection's
//   round-off for 1000 steps.
//   Outlet: a box of viscous fluid (rho = 1, eta = 1) whose top is open at p = 1 and whose
//   bottom wall has an open segment [0.375, 0.625] at p = 0 (the silo's boundaries; open: p
//   prescribed, zero normal gradient of both velocity components). Each step the flow in
//   through the top equals the flow out through the segment to the projection's tolerance;
//   the steady flow rate converges with resolution.
#include <quadflow/ns/navier_stokes.hpp>

#include "refine.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

namespace {

using qf::Side;

/// the flow through the boundary faces of a side (outward positive), over [begin, end)
double boundary_flow(qf::Tree& t, qf::FaceVector uf, Side side, double begin = -1e30, double end = 1e30) {
  const int B = t.block_size();
  double q = 0.0;
  for (const auto b : t.leaves()) {
    const double h = t.h(b);
    const int dx = side == Side::left ? -1 : side == Side::right ? 1 : 0;
    const int dy = side == Side::bottom ? -1 : side == Side::top ? 1 : 0;
    if (t.topology().neighbour(b, qf::Tree::Topo::direction({dx, dy})) != qf::Tree::Topo::outside) continue;
    for (int k = 0; k < B; ++k) {
      const double along = dx != 0 ? t.y(b, k) : t.x(b, k);
      if (along < begin || along > end) continue;
      const double v = dx != 0 ? t.face_x(uf, b)[(dx > 0 ? B : 0) + k * (B + 1)]
                               : t.face_y(uf, b)[k + (dy > 0 ? B : 0) * B];
      q += (dx + dy) * v * h;
    }
  }
  return q;
}

double max_velocity(qf::Tree& t, qf::Vector u) {
  double m = 0.0;
  for (const auto b : t.leaves())
    for (int j = 0; j < t.block_size(); ++j)
      for (int i = 0; i < t.block_size(); ++i)
        m = std::max({m, std::abs(t.at(u.x, b, i, j)), std::abs(t.at(u.y, b, i, j))});
  return m;
}

struct Outlet {
  double q_top = 0.0, q_outlet = 0.0, worst_imbalance = 0.0;
  long steps = 0;
  bool converged = true;
};

Outlet outlet(int level, double begin, double end, double dt_max) {
  qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 1, 1}, {8, level});
  refine(t, level, level, [](double, double) { return false; });
  qf::NSParams params;
  params.dt_max = dt_max;
  params.growth = 10.0;
  qf::NavierStokes ns(t, params);
  std::fill(t.data(ns.eta).begin(), t.data(ns.eta).end(), 1.0);
  for (auto side : {Side::left, Side::right, Side::bottom}) {
    t.set_bc(ns.u.x, side, qf::dirichlet(0.0));
    t.set_bc(ns.u.y, side, qf::dirichlet(0.0));
    t.set_bc(ns.p, side, qf::neumann(0.0));
  }
  for (auto f : {ns.u.x, ns.u.y}) {
    t.set_bc(f, Side::top, qf::neumann(0.0));
    t.set_bc(f, Side::bottom, begin, end, qf::neumann(0.0));
  }
  t.set_bc(ns.p, Side::top, qf::dirichlet(1.0));
  t.set_bc(ns.p, Side::bottom, begin, end, qf::dirichlet(0.0));
  ns.refresh();
  Outlet r;
  qf::Array previous;
  for (int n = 0; n < 2000; ++n) {
    previous = t.data(ns.u.y);
    const auto st = ns.step();
    r.converged = r.converged && st.pressure.converged && st.viscous.converged;
    r.q_top = -boundary_flow(t, ns.uf, Side::top);
    r.q_outlet = boundary_flow(t, ns.uf, Side::bottom);
    r.worst_imbalance = std::max(r.worst_imbalance, std::abs(r.q_top - r.q_outlet));
    r.steps = ns.steps();
    double change = 0.0;
    for (std::size_t k = 0; k < previous.size(); ++k)
      change = std::max(change, std::abs(t.data(ns.u.y)[k] - previous[k]));
    if (change < 1e-10) break;
  }
  return r;
}

} // namespace

TEST(Gravity, TwoFluidsAtRestStayAtRestForAThousandSteps) {
  // rho 1000 below y = 0.4 + 0.3 / 32, 1 above, eta 1e-2 (the viscous solve runs too), g =
  // (0, -1), dt = 1e-2, walls; levels 5 to 7 with the finer band across the interface. The
  // pressure solve to 2e-8 absolute (its round-off floor is near 1e-9 with p ~ 400 and h =
  // 1/128): the velocity stays near dt h times that residue, measured 3.4e-12 after 1000
  // steps (1.0e-10 with 1e-7). With alpha the mean of 1 / rho on the faces instead of
  // 1 / (the mean of rho), the same run grew by 0.8% a step to 1.3e-8.
  qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 1, 1}, {8, 7});
  const double interface = 0.4 + 0.3 / 32;
  refine(t, 5, 7, [&](double, double y) { return std::abs(y - interface - 0.06) < 0.05; });
  qf::NSParams params;
  params.ay = -1.0;
  params.dt_max = 1e-2;
  params.pressure.tolerance = 2e-8;
  qf::NavierStokes ns(t, params);
  for (auto side : {Side::left, Side::right, Side::bottom, Side::top}) {
    t.set_bc(ns.u.x, side, qf::dirichlet(0.0));
    t.set_bc(ns.u.y, side, qf::dirichlet(0.0));
    t.set_bc(ns.p, side, qf::neumann(0.0));
  }
  for (const auto b : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) {
        t.at(ns.rho, b, i, j) = t.y(b, j) < interface ? 1000.0 : 1.0;
        t.at(ns.eta, b, i, j) = 1e-2;
      }
  ns.refresh();
  double worst = 0.0;
  bool converged = true;
  for (int n = 0; n < 1000; ++n) {
    const auto st = ns.step();
    converged = converged && st.pressure.converged && st.viscous.converged;
    worst = std::max(worst, max_velocity(t, ns.u));
  }
  std::printf("1000 steps: largest velocity %.3e\n", worst);
  EXPECT_TRUE(converged);
  EXPECT_LT(worst, 1e-10);
}

TEST(OpenBoundary, AChannelOpenAtBothEndsCarriesPoiseuillesFlowRate) {
  // the whole bottom open: plane Poiseuille flow between the side walls under the pressure
  // drop 1 over the height 1, flow rate 1 / 12 exactly; measured errors 6.5e-4, 1.6e-4,
  // 4.1e-5 at 16, 32, 64 cells across (order 2.00)
  double previous = 0.0;
  for (int level = 4; level <= 6; ++level) {
    const Outlet r = outlet(level, -1.0, 2.0, 0.02);
    const double error = std::abs(r.q_outlet - 1.0 / 12);
    std::printf("level %d: flow %.6f, error %.2e, %ld steps\n", level, r.q_outlet, error, r.steps);
    EXPECT_TRUE(r.converged);
    if (level > 4) {
      EXPECT_NEAR(std::log2(previous / error), 2.0, 0.2);
    }
    previous = error;
  }
}

TEST(OpenBoundary, TheInflowThroughTheTopLeavesThroughTheOutletSegment) {
  // the outlet [0.375, 0.625] on cell faces at every level; dt = 0.02 (16 h)^2, refined with
  // h^2. The balance: the projection leaves |div uf| <= 1e-6 dt in every cell, so the net
  // flow out of the unit box is below 1e-6 dt (measured below 1.1e-9 with dt <= 0.02).
  // The flow rate: 0.018987, 0.014795, 0.013094 at 16^2..64^2, order 1.30 (1.18 from 32^2
  // to 128^2: 0.012345). The steady state of the approximate projection depends on dt: the
  // cell velocity keeps a divergence of order dt h^2 d^4 p, and p is singular at the corners
  // where the wall meets the segment. At a fixed dt = 0.02 the flow rate converged at order
  // 0.57 only (64^2: 0.014970 against 0.013094 at dt = 1.25e-3), with dt refined as h at
  // 0.94.
  const Outlet coarse = outlet(4, 0.375, 0.625, 0.02), middle = outlet(5, 0.375, 0.625, 0.005),
               fine = outlet(6, 0.375, 0.625, 0.00125);
  const Outlet* runs[] = {&coarse, &middle, &fine};
  for (int k = 0; k < 3; ++k) {
    const Outlet* r = runs[k];
    std::printf("flow in %.6f out %.6f, worst imbalance %.2e, %ld steps\n", r->q_top, r->q_outlet,
                r->worst_imbalance, r->steps);
    EXPECT_TRUE(r->converged);
    EXPECT_LT(r->worst_imbalance, 1e-6 * 0.02 * std::pow(4.0, -k));
  }
  const double order =
      std::log2(std::abs(coarse.q_outlet - middle.q_outlet) / std::abs(middle.q_outlet - fine.q_outlet));
  std::printf("flow rate order %.2f\n", order);
  EXPECT_GE(order, 1.0);
}
