// Coarse-grained stress from the grains (contact/coarse_grain.hpp), against exact values
// (units d = 1, g = 1, mass = area):
//   - kinetic: grains without contacts, of masses 1 and 3, moving apart about a drift U:
//     sigma_k = sum m v' v' / A exactly, whatever U (the drift is the mean flow, not
//     stress), averaged over two samples;
//   - contact: a column of N = 8 disks at rest on the floor, whose every contact carries
//     exactly the weight above it (contact/solver.hpp; ContactStatic): in the unit square
//     holding the contact below disk k, sigma_yy = (N - k) m g |l_y| / A with the branch
//     |l_y| = 1 between disks and the grain's half 0.5 at the floor, sigma_xx = 0, and the
//     kinetic part nil.
#include <granular/contact/coarse_grain.hpp>
#include <granular/contact/system.hpp>

#include "report.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace {

using granular::contact::CoarseCell;
using granular::contact::CoarseGrainer;
using granular::contact::Params;
using granular::contact::Segment;
using granular::contact::System;

// Round-off: the sums are of a few terms of order 1.
TEST(ContactCoarseGrain, KineticStressIsTheMomentumFluxAboutTheMean) {
  Params p;
  p.gx = p.gy = 0.0;
  System s(p);
  const auto a = s.add_disk(2.0, 2.0, 0.5, 1.0), b = s.add_disk(8.0, 7.0, 0.5, 3.0);
  // a 10 x 10 square from (0, 0), the region as wide
  CoarseGrainer g(0.0, 0.0, 10.0, 1, 1, 0.0, 10.0, 0.0);
  const double U = 5.0, V = -2.0; // the drift
  // sample 1: v' = (1, 2) and (-1/3, -2/3); sample 2: (0.5, 0) and (-1/6, 0)
  const double va[2][2] = {{1.0, 2.0}, {0.5, 0.0}};
  double kxx = 0, kyy = 0, kxy = 0;
  for (const auto& w : va) {
    auto& d = s.disks();
    const auto i = s.index_of(a), j = s.index_of(b);
    d.vx[i] = U + w[0], d.vy[i] = V + w[1];
    d.vx[j] = U - w[0] / 3.0, d.vy[j] = V - w[1] / 3.0;
    g.add(s);
    // the sample's m v' v' of the two grains
    kxx += w[0] * w[0] + 3.0 * (w[0] / 3.0) * (w[0] / 3.0);
    kyy += w[1] * w[1] + 3.0 * (w[1] / 3.0) * (w[1] / 3.0);
    kxy += w[0] * w[1] + 3.0 * (w[0] / 3.0) * (w[1] / 3.0);
  }
  // both samples have the same mean, so the fluctuations about the averaged mean are these
  const double A = 100.0, S = 2.0;
  const CoarseCell c = g.cells().at(0);
  EXPECT_NEAR(c.u, U, 1e-14);
  EXPECT_NEAR(c.v, V, 1e-14);
  EXPECT_NEAR(c.kxx, kxx / (S * A), 1e-15);
  EXPECT_NEAR(c.kyy, kyy / (S * A), 1e-15);
  EXPECT_NEAR(c.kxy, kxy / (S * A), 1e-15);
  EXPECT_NEAR(c.p_kinetic(), 0.5 * (kxx + kyy) / (S * A), 1e-15);
  EXPECT_EQ(c.p_contact(), 0.0);
  EXPECT_NEAR(c.phi, 2.0 * 3.14159265358979323846 * 0.25 / A, 1e-15);
}

// dt = 1e-3, tol 1e-15 (as ContactStatic's column, whose impulses are exact to 1e-14), 100
// steps at rest, one sample: sigma_yy to 1e-11 of its largest value, 8 m g / A.
TEST(ContactCoarseGrain, ContactStressOfAColumnIsTheWeightAbove) {
  const int N = 8;
  Params p;
  p.dt = 1e-3;
  p.solver.tol = 1e-15;
  p.solver.check_every = 1;
  p.solver.max_sweeps = 100000;
  System s(p);
  s.add_wall(Segment{-5, 0, 5, 0});
  for (int k = 0; k < N; ++k) s.add_disk(0.0, 0.5 + k, 0.5, 1.0);
  for (int n = 0; n < 100; ++n) s.step();
  // unit squares across the column, offset so that the contact points (y = 0, 1, .. N - 1)
  // lie inside them: square k holds the contact below disk k
  CoarseGrainer g(-0.5, -0.25, 1.0, 1, N + 1, -0.5, 0.5, -0.25);
  g.add(s);
  const auto cells = g.cells();
  double worst = 0.0, worst_kinetic = 0.0;
  for (int k = 0; k <= N; ++k) {
    const CoarseCell& c = cells.at(static_cast<std::size_t>(k));
    const double branch = k == 0 ? 0.5 : 1.0;
    const double expected = k < N ? (N - k) * branch : 0.0; // A = 1
    worst = std::max({worst, std::abs(c.syy - expected), std::abs(c.sxx), std::abs(c.sxy)});
    worst_kinetic = std::max(worst_kinetic, std::abs(c.p_kinetic()));
  }
  EXPECT_LT(worst, 1e-11 * N);
  EXPECT_LT(worst_kinetic, 1e-20);
  RecordProperty("worst_stress_error", sci(worst));
}

} // namespace
