// The cycle detector of the NLGS solve (contact/cycles.hpp) on residual sequences of known
// kind: cycles of period 1, 2 and 30 checks are found, a cycle that is approached is found
// only once its residuals repeat to the detector's 1e-5, and slow solves (monotone or
// oscillating, converging at 5e-4 per check) are never taken for cycles.
//
// And the latch (SolverParams::latch_cycles) on a step that stalls: the W = 30 d silo
// (`silo_discrete --W 30 --H 30 --dt 0.004`, the pile of seed 1, L = 14.0625 d) just before
// its step 616 (t = 2.464), as snapshot() wrote it (data/stalled_step_w30_dt4e-3.bin; 852
// grains, with their impulses as the warm start). Without the latch its sweeps cycle: at a
// cap of 3000 it stops at a residual near 3e-3. With it the step converges to tol 1e-4
// within the silo's cap of 1000, no overlap above 1e-3 d is left, and the end velocities
// obey the law to 1e-5 sqrt(g d) (active contacts at their target normal velocity,
// sticking ones without slip, sliding ones against it, passive ones separating or passive
// by their predicted gap), except that the latch holds some contact active with a gap.
#include <granular/contact/cycles.hpp>
#include <granular/contact/silo.hpp>

#include "stalled_step.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

namespace {

using granular::contact::CycleDetector;

/// the index of the first check reported as a cycle, or -1
template <class F> int first_cycle(int checks, F&& residual) {
  CycleDetector d;
  for (int k = 0; k < checks; ++k)
    if (d.cycles(residual(k))) return k;
  return -1;
}

TEST(ContactCycles, ConstantResidualIsAPeriodOneCycle) {
  // the earliest a cycle can be told: two residuals repeating the ones before them
  EXPECT_EQ(first_cycle(100, [](int) { return 3.549e-3; }), 2);
}

TEST(ContactCycles, FlipFlopIsAPeriodTwoCycle) {
  EXPECT_EQ(first_cycle(100, [](int k) { return k % 2 ? 2e-3 : 7e-4; }), 3);
}

TEST(ContactCycles, ApproachedCycleOfThirtyChecksIsFoundOnceItRepeats) {
  // the stalled silo step: a period of 300 sweeps (30 checks), residuals near 3e-3,
  // approached geometrically: r_k = c_(k mod 30) (1 + a q^k)
  std::mt19937_64 gen(7);
  std::uniform_real_distribution<double> level(1e-3, 4e-3);
  std::vector<double> c(30);
  for (double& v : c) v = level(gen);
  const double a = 0.5, q = 0.9;
  const auto r = [&](int k) { return c[static_cast<std::size_t>(k % 30)] * (1.0 + a * std::pow(q, k)); };
  const int found = first_cycle(2000, r);
  ASSERT_GE(found, 0);
  // found when (and not before) the two newest residuals repeat to 1e-5 at period 30,
  // or by chance at a shorter one (the c's differ by far more than 1e-5, so none can)
  const auto rel = [&](int k) { return std::abs(r(k) - r(k - 30)) / r(k); };
  EXPECT_LE(std::max(rel(found), rel(found - 1)), CycleDetector::repeat);
  EXPECT_GT(std::max(rel(found - 1), rel(found - 2)), CycleDetector::repeat);
}

TEST(ContactCycles, PeriodBeyondTheRingIsNotFound) {
  // 60 checks is longer than max_period: the detector does not claim to see it
  ASSERT_LT(CycleDetector::max_period, 60);
  std::mt19937_64 gen(11);
  std::uniform_real_distribution<double> level(1e-3, 4e-3);
  std::vector<double> c(60);
  for (double& v : c) v = level(gen);
  EXPECT_EQ(first_cycle(3000, [&](int k) { return c[static_cast<std::size_t>(k % 60)]; }), -1);
}

TEST(ContactCycles, SlowSolvesAreNotCycles) {
  // monotone: 5e-4 per check (2e4 checks to fall by a factor e^10)
  EXPECT_EQ(first_cycle(20000, [](int k) { return 1e-2 * std::pow(1.0 - 5e-4, k); }), -1);
  // oscillating about a slow decay, as a sweep with sliding contacts does
  EXPECT_EQ(
      first_cycle(20000,
                  [](int k) { return 1e-2 * std::pow(1.0 - 5e-4, k) * (1.0 + 0.3 * std::sin(0.7 * k)); }),
      -1);
  // and a period-3 pattern that shrinks by 1e-4 a check
  EXPECT_EQ(first_cycle(20000,
                        [](int k) {
                          const double c[3] = {1e-3, 2e-3, 1.5e-3};
                          return c[k % 3] * std::pow(1.0 - 1e-4, k);
                        }),
            -1);
}

/// the System of the stalled step, with the silo's law and solver and the given latch and cap
granular::contact::System stalled_step(bool latch, int cap) {
  return stalled_step_silo([&](granular::contact::Params& p) {
    p.solver.latch_cycles = latch;
    p.solver.max_sweeps = cap;
  });
}

TEST(ContactCycles, WithoutTheLatchTheStalledStepCycles) {
  granular::contact::System s = stalled_step(false, 3000);
  ASSERT_EQ(s.disks().size(), 852u);
  const auto st = s.step();
  EXPECT_TRUE(st.cap_hit);
  EXPECT_FALSE(st.latched);
  EXPECT_GT(st.residual, 10 * 1e-4); // stuck far above the tolerance, not merely slow
  std::printf("without the latch: %d sweeps, residual %.3e\n", st.sweeps, st.residual);
}

TEST(ContactCycles, TheLatchLetsTheStalledStepConverge) {
  granular::contact::System s = stalled_step(true, 1000);
  const auto st = s.step();
  EXPECT_TRUE(st.latched);
  EXPECT_FALSE(st.cap_hit);
  EXPECT_LE(st.residual, 1e-4);
  EXPECT_LE(st.max_interpenetration, 1e-3);
  // the law at the end velocities, contact by contact (the walls are at rest): an active
  // contact reaches its target normal velocity, and sticks unless it slides at mu P_n
  // against its slip; a passive one separates at least as fast as its target, or was
  // passive by its predicted gap. g_hat is that of the activation test, on the velocity
  // without the contact's own impulse, b_n = u_n - W_nn P_n; an active contact with
  // g_hat > 0 is one the latch holds
  const double h = 0.004, theta = 0.5, mu = 0.5;
  double worst_normal = 0.0, worst_stick = 0.0;
  std::size_t latched_open = 0, sliding = 0;
  for (const auto& c : s.contacts()) {
    const auto [un, ut] = local_velocity(s, c);
    const double bn = un - c.wn * c.pn;
    const double g_hat = c.gap + h * (1.0 - theta) * c.un0 + h * (1.0 - theta * c.en) * bn;
    if (c.pn > 0.0) {
      worst_normal = std::max(worst_normal, std::abs(un - c.target));
      latched_open += g_hat > 0.0 ? 1 : 0;
      if (std::abs(c.pt) < mu * c.pn * (1 - 1e-9))
        worst_stick = std::max(worst_stick, std::abs(ut));
      else {
        ++sliding;
        EXPECT_LE(c.pt * ut, 0.0) << "a sliding contact's friction opposes its slip";
      }
    } else if (g_hat <= 0.0) {
      worst_normal = std::max(worst_normal, std::max(0.0, c.target - un));
    }
  }
  // the solve stops at a residual near 1e-7, and both come out near 2e-7 sqrt(g d): 1e-5
  // is 2.5e-3 of one step's gravity, h g = 0.004
  EXPECT_LE(worst_normal, 1e-5);
  EXPECT_LE(worst_stick, 1e-5);
  EXPECT_GT(latched_open, 0u) << "the latch held no contact open: nothing was latched";
  std::printf("at the end: worst normal velocity off the law %.2e, worst sticking slip %.2e, %zu sliding, "
              "%zu active with g_hat > 0 (latched open)\n",
              worst_normal, worst_stick, sliding, latched_open);
  std::printf("with the latch: %d sweeps, residual %.3e, %zu active contacts, overlap %.2e\n", st.sweeps,
              st.residual, st.active, st.max_interpenetration);
}

} // namespace
