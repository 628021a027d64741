// A disk on an incline (a wall segment at angle theta, gravity g = 1 vertical, mu = 0.5):
//   - rotation locked (a block): sticks iff tan(theta) <= mu, else slides with
//     a = g (sin theta - mu cos theta);
//   - free disk (I = 1/2 m r^2): rolls without slipping iff tan(theta) <= 3 mu, with
//     a = 2/3 g sin theta and f_t/f_n = tan(theta)/3, else slides with
//     a = g (sin theta - mu cos theta) and angular acceleration 2 mu g cos(theta) / r.
// The forces are constant and friction is implicit, so the discrete solution is exact per
// step: v^n = n h a (checked to 1e-11 after 1000 steps of dt = 1e-3, solver tol 1e-12). The
// gap stays constant (the normal velocity is exactly 0 on the flat wall) to 1e-13. Each
// threshold is tested on both sides (26 vs 27 degrees, 56 vs 57 degrees).
#include <granular/contact/system.hpp>

#include <gtest/gtest.h>

#include <cmath>

namespace {

using granular::contact::Params;
using granular::contact::Segment;
using granular::contact::System;

struct Slope {
  double vs;    // velocity down the slope
  double vn;    // velocity along the outward normal
  double omega; // angular velocity
  double ratio; // |f_t| / f_n at the contact
  double gap_drift;
};

Slope incline(double degrees, bool locked, int steps) {
  const double th = degrees * M_PI / 180, r = 0.5;
  Params p;
  p.dt = 1e-3;
  p.mu = 0.5;
  p.e = 0.5;
  p.solver.tol = 1e-12;
  p.solver.check_every = 1;
  System s(p);
  const double c = std::cos(th), sn = std::sin(th), L = 50;
  s.add_wall(Segment{-L * c, -L * sn, L * c, L * sn});
  // outward normal (-sin, cos); down-slope direction (-cos, -sin)
  const auto id = s.add_disk(-r * sn, r * c, r, 1.0);
  if (locked) s.lock_rotation(id);
  double g0 = 0, drift = 0;
  for (int n = 0; n < steps; ++n) {
    s.step();
    const auto& k = s.contacts().at(0);
    if (n == 0) g0 = k.gap;
    drift = std::max(drift, std::abs(k.gap - g0));
  }
  const auto& d = s.disks();
  const auto& k = s.contacts().at(0);
  return {-d.vx[0] * c - d.vy[0] * sn, -d.vx[0] * sn + d.vy[0] * c, d.omega[0], std::abs(k.pt) / k.pn, drift};
}

constexpr int steps = 1000;
constexpr double t_end = steps * 1e-3, mu = 0.5, r = 0.5;

TEST(ContactIncline, LockedDiskSticksBelowFrictionAngle) {
  for (double deg : {20.0, 26.0}) {
    const double th = deg * M_PI / 180;
    ASSERT_LE(std::tan(th), mu);
    const Slope run = incline(deg, true, steps);
    EXPECT_NEAR(run.vs, 0.0, 1e-13) << deg;
    EXPECT_NEAR(run.vn, 0.0, 1e-13) << deg;
    EXPECT_NEAR(run.ratio, std::tan(th), 1e-11) << deg;
    EXPECT_LT(run.gap_drift, 1e-13);
  }
}

TEST(ContactIncline, LockedDiskSlidesAboveFrictionAngle) {
  for (double deg : {27.0, 30.0}) {
    const double th = deg * M_PI / 180;
    ASSERT_GT(std::tan(th), mu);
    const Slope run = incline(deg, true, steps);
    EXPECT_NEAR(run.vs, (std::sin(th) - mu * std::cos(th)) * t_end, 1e-11) << deg;
    EXPECT_NEAR(run.vn, 0.0, 1e-13) << deg;
    EXPECT_NEAR(run.ratio, mu, 1e-12) << deg;
    EXPECT_EQ(run.omega, 0.0);
    EXPECT_LT(run.gap_drift, 1e-13);
  }
}

TEST(ContactIncline, FreeDiskRollsWithoutSlipping) {
  for (double deg : {30.0, 56.0}) {
    const double th = deg * M_PI / 180;
    ASSERT_LE(std::tan(th), 3 * mu);
    const Slope run = incline(deg, false, steps);
    EXPECT_NEAR(run.vs, 2.0 / 3.0 * std::sin(th) * t_end, 1e-11) << deg;
    EXPECT_NEAR(run.vs - r * run.omega, 0.0, 1e-11) << "slip at " << deg; // contact point at rest
    EXPECT_NEAR(run.ratio, std::tan(th) / 3, 1e-11) << deg;
    EXPECT_NEAR(run.vn, 0.0, 1e-13) << deg;
    EXPECT_LT(run.gap_drift, 1e-13);
  }
}

TEST(ContactIncline, FreeDiskSlidesAboveThreeMu) {
  for (double deg : {57.0, 60.0}) {
    const double th = deg * M_PI / 180;
    ASSERT_GT(std::tan(th), 3 * mu);
    const Slope run = incline(deg, false, steps);
    EXPECT_NEAR(run.vs, (std::sin(th) - mu * std::cos(th)) * t_end, 1e-11) << deg;
    EXPECT_NEAR(run.omega, 2 * mu * std::cos(th) / r * t_end, 1e-11) << deg;
    EXPECT_GT(run.vs - r * run.omega, 1e-3) << "must slip at " << deg;
    EXPECT_NEAR(run.ratio, mu, 1e-12) << deg;
    EXPECT_LT(run.gap_drift, 1e-13);
  }
}

} // namespace
