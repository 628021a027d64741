// The continuum silo's physics (examples/silo), make validate: each check runs the silo to
// T0 at maxlevel 6 (cells of 1.41 d at W = 90 d) and prints its figures.
//   - a constant rate: the two half-window slopes of Qbar within 3%;
//   - Beverloo's independence of the fill height (H = 45 d against 90 d) and of the width
//     (W = 90 d at maxlevel 6 against 180 d at maxlevel 7, the same cells): Qbar within 5%;
//   - a low constant friction (mu_s = 0.05, dmu = 0): the rate falls as the level drops, the
//     half-window slopes differing by more than 15% (Torricelli-like, the clepsydra);
//   - the cap: Qbar within 3% for eta_max from 1e2 to 1e4 eta_min;
//   - the numerics: Qbar within 1% with solver tolerances ten times tighter, and with the
//     time step halved (CFL 0.25);
//   - the walls: no-slip against free-slip within 3%, all walls and the side walls only;
//   - reported, not gated: the harmonic instead of the arithmetic mixture, and the exit box
//     (the region below the outlet under a floor plate) instead of the open outlet.
#include "../../examples/silo/silo_case.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

namespace {

silo::Settings base() {
  silo::Settings s;
  s.maxlevel = 6;
  s.end_T0 = 1.0;
  s.profile_times.clear();
  return s;
}

/// The run's measures; every solve converged at its first attempt.
granular::DischargeMeasures run(const silo::Settings& s, const std::string& name) {
  const auto r = silo::run(s);
  EXPECT_FALSE(r.failed) << name << ": " << r.failure;
  EXPECT_TRUE(r.every_solve_converged) << name;
  const auto& m = r.measures;
  std::printf(
      "%-28s Qbar %8.4f (halves %8.4f %8.4f, ratio %.4f)%s T0 %7.2f, %ld steps, %.0f leaves, %.1f s\n",
      name.c_str(), m.qbar, m.qbar_first_half, m.qbar_second_half, m.qbar_first_half / m.qbar_second_half,
      m.partial ? " partial" : "", m.T0, r.steps, r.mean_leaves, r.seconds);
  std::fflush(stdout);
  return m;
}

double change(double a, double b) { return a / b - 1.0; }

} // namespace

TEST(SiloValidate, ConstantRateAndIndependentOfTheFillHeight) {
  const auto full = run(base(), "H = 90");
  EXPECT_LT(std::abs(change(full.qbar_first_half, full.qbar_second_half)), 0.03);
  auto s = base();
  s.H = 45.0;
  const auto half = run(s, "H = 45");
  std::printf("Qbar H = 45 against 90: %+.2f%%\n", 100.0 * change(half.qbar, full.qbar));
  EXPECT_LT(std::abs(change(half.qbar, full.qbar)), 0.05);
}

TEST(SiloValidate, IndependentOfTheWidthAtTheSameCells) {
  const auto narrow = run(base(), "W = 90, maxlevel 6");
  auto s = base();
  s.W = 180.0;
  s.maxlevel = 7;
  s.minlevel = 5; // the same coarsest cells (5.6 d)
  const auto wide = run(s, "W = 180, maxlevel 7");
  std::printf("Qbar W = 180 against 90: %+.2f%%\n", 100.0 * change(wide.qbar, narrow.qbar));
  EXPECT_LT(std::abs(change(wide.qbar, narrow.qbar)), 0.05);
}

TEST(SiloValidate, LowFrictionEmptiesLikeAClepsydra) {
  auto s = base();
  s.mu_s = 0.05;
  s.dmu = 0.0;
  const auto m = run(s, "mu_s 0.05, dmu 0");
  std::printf("halves differ by %+.2f%%\n", 100.0 * change(m.qbar_first_half, m.qbar_second_half));
  EXPECT_GT(change(m.qbar_first_half, m.qbar_second_half), 0.15);
}

TEST(SiloValidate, IndependentOfTheCap) {
  const auto reference = run(base(), "eta_max 1e4");
  for (const double cap : {1e2, 1e3}) {
    auto s = base();
    s.eta_max = cap;
    const auto m = run(s, "eta_max " + std::to_string(cap));
    std::printf("Qbar eta_max %g against 1e4: %+.2f%%\n", cap, 100.0 * change(m.qbar, reference.qbar));
    EXPECT_LT(std::abs(change(m.qbar, reference.qbar)), 0.03);
  }
}

TEST(SiloValidate, ConvergedInTheSolverTolerancesAndTheTimeStep) {
  const auto reference = run(base(), "reference");
  auto tight = base();
  tight.viscous_tolerance /= 10;
  tight.pressure_tolerance /= 10;
  const auto t = run(tight, "tolerances / 10");
  auto half_dt = base();
  half_dt.cfl = 0.25;
  const auto h = run(half_dt, "CFL 0.25");
  std::printf("Qbar tolerances / 10: %+.3f%%, CFL 0.25: %+.3f%%\n", 100.0 * change(t.qbar, reference.qbar),
              100.0 * change(h.qbar, reference.qbar));
  EXPECT_LT(std::abs(change(t.qbar, reference.qbar)), 0.01);
  EXPECT_LT(std::abs(change(h.qbar, reference.qbar)), 0.01);
}

TEST(SiloValidate, WallsAndMixture) {
  const auto reference = run(base(), "no-slip, arithmetic");
  auto slip = base();
  slip.free_slip = true;
  const auto f = run(slip, "free-slip");
  auto sides = base();
  sides.free_slip = true;
  sides.free_slip_bottom = false;
  const auto fs = run(sides, "free-slip side walls");
  auto harmonic = base();
  harmonic.mixture = qf::vof::Mixture::harmonic;
  const auto h = run(harmonic, "harmonic mixture");
  std::printf(
      "Qbar free-slip against no-slip: %+.2f%% (side walls only: %+.2f%%); harmonic against arithmetic "
      "(reported): %+.2f%%\n",
      100.0 * change(f.qbar, reference.qbar), 100.0 * change(fs.qbar, reference.qbar),
      100.0 * change(h.qbar, reference.qbar));
  EXPECT_LT(std::abs(change(fs.qbar, reference.qbar)), 0.03);
  EXPECT_LT(std::abs(change(f.qbar, reference.qbar)), 0.03);
}

TEST(SiloValidate, ExitBoxReported) {
  const auto open = run(base(), "open outlet");
  auto boxed = base();
  boxed.exit_box = true;
  // every solve at its first attempt: with the box the pressure is solved by BiCGStab,
  // where the plain cycles needed retries on 44 of 1623 steps once air reached the outlet
  // (t > 100, T0 = 109; docs/silo.md)
  const auto box = run(boxed, "exit box");
  std::printf("Qbar with the exit box against the open outlet (reported): %+.2f%%\n",
              100.0 * change(box.qbar, open.qbar));
  EXPECT_LT(std::abs(change(box.qbar_first_half, box.qbar_second_half)), 0.03);
}
