// Focused sweeps (SolverParams::focus, contact/solver.hpp) on the W = 30 d silo just before
// its step 616 (the state of test_contact_cycles: data/stalled_step_w30_dt4e-3.bin, 852
// grains with their impulses as the warm start), in coloured sweeps of 2 strips, with the
// silo's latch, tol 1e-4 and the silo's dt = 4e-3:
// - a focused solve stops only where a full sweep meets the tolerance: its residual is
//   that of a check, at most 1e-4, and its end velocities obey the contact law as well as
//   those of the solve without focus (the same bound, 1e-5 sqrt(g d): 2.5e-3 of one step's
//   gravity h g), with no overlap above 1e-3 d. The focus factor of 1000, which leaves the
//   sweeps between checks almost nothing, still ends converged;
// - the focus sets only the order of the sweeps' work, never the thread timing: 10 steps
//   on the sweeps without OpenMP, on the strips' parallel sweeps with one thread and with
//   two, and on the plain coloured sweeps of one and two threads give the same bits.
#include <granular/contact/silo.hpp>

#include "stalled_step.hpp"

#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace {

using namespace granular::contact;

constexpr double h = 0.004;

/// the System of the stalled step with coloured sweeps, `strips` strips and focus `focus`;
/// the sweeps run on the threads from `parallel_min` contacts
System stalled_step(float focus, int strips, std::ptrdiff_t parallel_min) {
  return stalled_step_silo([&](Params& p) {
    p.solver.coloured = true;
    p.solver.strips = strips;
    p.solver.focus = focus;
    p.solver.max_sweeps = 20000;
    p.parallel_min = p.strips_parallel_min = parallel_min;
  });
}

/// the worst departure from the law at the end velocities (the walls at rest): an active
/// contact's normal velocity from its target and a sticking one's slip; a passive one
/// that its predicted gap makes active must not approach faster than its target
double worst_off_the_law(const System& s) {
  const double theta = 0.5, mu = 0.5;
  double worst = 0.0;
  for (const auto& c : s.contacts()) {
    const auto [un, ut] = local_velocity(s, c);
    const double g_hat = c.gap + h * (1.0 - theta) * c.un0 + h * (1.0 - theta * c.en) * (un - c.wn * c.pn);
    if (c.pn > 0.0) {
      worst = std::max(worst, std::abs(un - c.target));
      if (std::abs(c.pt) < mu * c.pn * (1 - 1e-9)) worst = std::max(worst, std::abs(ut));
    } else if (g_hat <= 0.0) {
      worst = std::max(worst, std::max(0.0, c.target - un));
    }
  }
  return worst;
}

TEST(ContactFocus, AFocusedSolveEndsOnAFullSweepThatMeetsTheTolerance) {
  for (const float focus : {0.0f, 1.0f, 1000.0f}) {
    System s = stalled_step(focus, 2, 1 << 30);
    ASSERT_EQ(s.disks().size(), 852u);
    const ContactStats st = s.step();
    EXPECT_FALSE(st.cap_hit) << "focus " << focus;
    EXPECT_LE(st.residual, 1e-4) << "focus " << focus;
    EXPECT_LE(st.max_interpenetration, 1e-3) << "focus " << focus;
    const double worst = worst_off_the_law(s);
    EXPECT_LE(worst, 1e-5) << "focus " << focus;
    std::printf(
        "focus %g: %d sweeps, residual %.3e, worst velocity off the law %.2e sqrt(g d), overlap %.2e d\n",
        static_cast<double>(focus), st.sweeps, st.residual, worst, st.max_interpenetration);
  }
}

/// the grains' state and the contacts' impulses after `steps` steps
std::vector<double> state_after(System s, int steps) {
  for (int k = 0; k < steps; ++k) s.step();
  std::vector<double> v;
  const auto& d = s.disks();
  for (std::size_t k = 0; k < d.size(); ++k)
    v.insert(v.end(), {d.x[k], d.y[k], d.phi[k], d.vx[k], d.vy[k], d.omega[k]});
  for (const auto& c : s.contacts()) v.insert(v.end(), {c.pn, c.pt});
  return v;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

TEST(ContactFocus, TheFocusedSweepsGiveTheSameBitsOnAnyNumberOfThreads) {
  const int steps = 10;
  omp_set_num_threads(1);
  const auto serial = state_after(stalled_step(1.0f, 2, 1 << 30), steps); // no OpenMP construct
  const auto one = state_after(stalled_step(1.0f, 2, 0), steps);          // the strips' parallel sweeps
  omp_set_num_threads(2);
  const auto two = state_after(stalled_step(1.0f, 2, 0), steps);
  EXPECT_TRUE(same_bits(serial, one));
  EXPECT_TRUE(same_bits(serial, two));
  // the plain coloured sweeps (no strips): a worksharing loop over each colour's contacts
  omp_set_num_threads(1);
  const auto plain_serial = state_after(stalled_step(1.0f, 0, 1 << 30), steps);
  omp_set_num_threads(2);
  const auto plain_two = state_after(stalled_step(1.0f, 0, 0), steps);
  EXPECT_TRUE(same_bits(plain_serial, plain_two));
  // and the focus does change the order of the work: not the solve without it
  const auto unfocused = state_after(stalled_step(0.0f, 2, 1 << 30), steps);
  EXPECT_FALSE(same_bits(serial, unfocused));
}

} // namespace
