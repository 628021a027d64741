// Energy and momentum (units d = 1, g = 1):
//   - free flight with theta = 1/2 is exact: q^{n+1} = q^n + h v^n + h^2 g / 2, so the
//     position is the parabola and E_kin + E_pot is constant to round-off over 1e6 steps;
//     theta = 1 is the negative control (it drifts);
//   - with theta = 1/2 the step's energy balance is the identity
//       E^{n+1} - E^n = sum_alpha P_alpha . (u_alpha^{n+1} + u_alpha^n) / 2
//     (u = H v with the step's frozen normals; gravity's work cancels): checked to round-off
//     on a frictional gas in a box and on the pile it settles into;
//   - the energy never rises without input: E^{n+1} <= E^n + 10 tol E on the dissipative
//     runs; in general it rises only by the identity's terms P_n u_n^n / 2 of contacts that
//     separate at the step's start and are pressed back within it (solver.hpp says why the
//     law keeps them), which an elastic gas meets at triple collisions: bounded by them;
//   - grain-grain collisions conserve momentum (gravity off, no walls) to round-off.
#include <granular/contact/system.hpp>

#include "report.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

namespace {

using granular::contact::Params;
using granular::contact::Segment;
using granular::contact::System;

double energy(const System& s) { return s.kinetic_energy() + s.potential_energy(); }

// dt = 1e-3, 1e6 steps (t = 1000, the disk falls 5e5 d): the position equals the parabola and
// the energy is constant, to the round-off of 1e6 additions: n u = 1e6 x 1.1e-16 = 1.1e-10
// relative (the error of the scheme itself is zero).
TEST(ContactEnergy, FreeFlightIsExact) {
  Params p;
  p.dt = 1e-3;
  System s(p);
  s.add_disk(0.0, 0.0, 0.5, 1.0);
  s.disks().vx[0] = 0.3;
  s.disks().vy[0] = 2.0;
  s.disks().omega[0] = 1.5;
  const double e0 = energy(s);
  const long steps = 1000000;
  for (long n = 0; n < steps; ++n) s.step();
  const double t = static_cast<double>(steps) * p.dt;
  const double tol = 1.1e-10;
  EXPECT_NEAR(s.disks().x[0], 0.3 * t, tol * 0.3 * t);
  EXPECT_NEAR(s.disks().y[0], 2.0 * t - 0.5 * t * t, tol * 0.5 * t * t);
  EXPECT_NEAR(s.disks().phi[0], 1.5 * t, tol * 1.5 * t);
  EXPECT_NEAR(s.disks().vy[0], 2.0 - t, tol * t);
  EXPECT_NEAR(energy(s), e0, tol * s.kinetic_energy());
}

// theta = 1 (implicit positions) is not conservative: after 1e4 steps (v = 10) the energy has
// drifted by h g v / 2 = 5e-3, 1e-4 of the kinetic energy; the check asks for 1e-5, far
// above theta = 1/2's round-off, so the free-flight test above can fail.
TEST(ContactEnergy, ThetaOneDriftsNegativeControl) {
  Params p;
  p.dt = 1e-3;
  p.theta = 1.0;
  System s(p);
  s.add_disk(0.0, 0.0, 0.5, 1.0);
  const double e0 = energy(s);
  for (int n = 0; n < 10000; ++n) s.step();
  EXPECT_GT(std::abs(energy(s) - e0), 1e-5 * s.kinetic_energy());
}

/// A frictional gas of polydisperse disks in a 20 x 20 box with random velocities; runs
/// `steps` steps and checks the identity and the bound at each one.
struct EnergyRun {
  double identity = 0;    // max |dE - sum P.(u1 + u0)/2| / E_scale
  double rise = 0;        // max (E^{n+1} - E^n) / E_scale
  double unexplained = 0; // max (E^{n+1} - E^n - sum_{u_n^n > 0} P_n u_n^n / 2) / E_scale
  double separating = 0;  // max over steps of that sum / E_scale
  double e_start = 0, e_end = 0;
  int steps_with_contacts = 0;
};
EnergyRun gas(double e, double mu, int steps) {
  Params p;
  p.dt = 1e-3;
  p.e = e;
  p.mu = mu;
  p.solver.tol = 1e-10;
  p.solver.max_sweeps = 100000;
  System s(p);
  const double L = 20;
  s.add_wall(Segment{0, 0, L, 0});
  s.add_wall(Segment{L, 0, L, L});
  s.add_wall(Segment{L, L, 0, L});
  s.add_wall(Segment{0, L, 0, 0});
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int j = 0; j < 12; ++j)
    for (int i = 0; i < 12; ++i) {
      const double d = 0.8 + 0.4 * U(rng);
      const auto id = s.add_disk(1 + 1.5 * i + 0.2 * U(rng), 1 + 1.5 * j + 0.2 * U(rng), d / 2, d * d);
      const std::size_t k = s.index_of(id);
      s.disks().vx[k] = 2 * (U(rng) - 0.5);
      s.disks().vy[k] = 2 * (U(rng) - 0.5);
      s.disks().omega[k] = 2 * (U(rng) - 0.5);
    }
  EnergyRun out;
  out.e_start = energy(s);
  const double scale = s.kinetic_energy() + std::abs(s.potential_energy());
  for (int n = 0; n < steps; ++n) {
    const double before = energy(s);
    s.step();
    const double after = energy(s);
    const auto& d = s.disks();
    double work = 0; // sum P.(u1 + u0)/2 over the contacts, with the step's normals
    double sep = 0;  // the separating contacts' normal terms P_n u_n^n / 2
    for (const auto& c : s.contacts()) {
      if (c.pn == 0 && c.pt == 0) continue;
      double vjx = 0, vjy = 0, rwj = 0;
      if (!c.is_wall()) vjx = d.vx[c.j], vjy = d.vy[c.j], rwj = d.r[c.j] * d.omega[c.j];
      const double dvx = vjx - d.vx[c.i], dvy = vjy - d.vy[c.i];
      const double un1 = dvx * c.nx + dvy * c.ny;
      const double ut1 = -dvx * c.ny + dvy * c.nx - (d.r[c.i] * d.omega[c.i] + rwj);
      work += c.pn * (un1 + c.un0) / 2 + c.pt * (ut1 + c.ut0) / 2;
      if (c.un0 > 0) sep += c.pn * c.un0 / 2;
    }
    out.unexplained = std::max(out.unexplained, (after - before - sep) / scale);
    out.separating = std::max(out.separating, sep / scale);
    out.steps_with_contacts += s.contacts().empty() ? 0 : 1;
    out.identity = std::max(out.identity, std::abs((after - before) - work) / scale);
    out.rise = std::max(out.rise, (after - before) / scale);
  }
  out.e_end = energy(s);
  return out;
}

// 144 disks, e = 0.5, mu = 0.5, dt = 1e-3, 6000 steps (the gas collapses into a pile):
// identity to 1e-13 of E_kin + |E_pot|, no rise above 10 tol = 1e-9, and it dissipates.
TEST(ContactEnergy, DissipativeGasNeverGainsEnergy) {
  const EnergyRun r = gas(0.5, 0.5, 6000);
  EXPECT_GT(r.steps_with_contacts, 5000);
  EXPECT_LT(r.identity, 1e-13);
  EXPECT_LT(r.rise, 1e-9);
  EXPECT_LT(r.unexplained, 1e-9);
  EXPECT_LT(r.e_end, r.e_start);
  RecordProperty("max_rise", sci(r.rise));
  RecordProperty("identity_error", sci(r.identity));
}

// The same gas, e = 1, mu = 0, 3000 steps: Newton's law with e = 1 conserves energy at binary
// impacts; each step's change is the identity's right side (to 1e-13), and any rise is
// accounted for by separating contacts pressed back within the step (to 1e-9: there are
// such events, the largest measured at 2.7e-4 of the energy).
TEST(ContactEnergy, ElasticFrictionlessGasIdentity) {
  const EnergyRun r = gas(1.0, 0.0, 3000);
  EXPECT_LT(r.identity, 1e-13);
  EXPECT_LT(r.unexplained, 1e-9);
  EXPECT_GT(r.separating, 1e-6); // the case exists in this run
  RecordProperty("max_rise", sci(r.rise));
  RecordProperty("identity_error", sci(r.identity));
}

// Gravity off, no walls, 200 disks on a lattice with random velocities, e = 0.5, mu = 0.5:
// total momentum conserved to 1e-13 over 3000 steps of collisions.
TEST(ContactEnergy, GrainCollisionsConserveMomentum) {
  Params p;
  p.dt = 1e-3;
  p.gy = 0.0;
  p.solver.tol = 1e-8;
  System s(p);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int j = 0; j < 10; ++j)
    for (int i = 0; i < 20; ++i) {
      const double d = 0.8 + 0.4 * U(rng);
      const auto id = s.add_disk(1.3 * i, 1.3 * j, d / 2, d * d);
      s.disks().vx[s.index_of(id)] = U(rng) - 0.5;
      s.disks().vy[s.index_of(id)] = U(rng) - 0.5;
    }
  auto momentum = [&](double& px, double& py) {
    px = py = 0;
    for (std::size_t k = 0; k < s.disks().size(); ++k)
      px += s.disks().m[k] * s.disks().vx[k], py += s.disks().m[k] * s.disks().vy[k];
  };
  double px0, py0;
  momentum(px0, py0);
  std::size_t active = 0;
  double worst = 0;
  for (int n = 0; n < 3000; ++n) {
    active += s.step().active;
    double px, py;
    momentum(px, py);
    worst = std::max({worst, std::abs(px - px0), std::abs(py - py0)});
  }
  EXPECT_GT(active, 100u); // there were collisions
  EXPECT_LT(worst, 1e-13);
}

} // namespace
