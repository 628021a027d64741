// The lid-driven cavity at Re = 100 on 128^2 (make validate: minutes): the centreline
// velocities within 0.01 of Ghia, Ghia & Shin (1982) at every tabulated point inside the
// cavity, and psi_min within 1% of their -0.103423; the adaptive run to the same finest
// level as well, on at most half the uniform run's leaves (their mean over the steps).
#include "../../examples/cavity/cavity_case.hpp"

#include <gtest/gtest.h>

#include <cstdio>

#ifndef QF_REFERENCE_DIR
#error "QF_REFERENCE_DIR: the folder of the reference data"
#endif

TEST(CavityValidate, Re100At128AgreesWithGhia) {
  cavity::Settings s;
  s.re = 100.0;
  s.level = 7;
  const auto r = cavity::run(s);
  ASSERT_TRUE(r.steady);
  const auto [du, dv] = cavity::ghia_deviation(r, QF_REFERENCE_DIR, 100.0);
  std::printf("%ld steps, %.1f s; deviation u %.4f, v %.4f; psi_min %.6f at (%.4f, %.4f)\n", r.steps,
              r.seconds, du, dv, r.psi_min, r.psi_min_x, r.psi_min_y);
  EXPECT_LE(du, 0.01);
  EXPECT_LE(dv, 0.01);
  EXPECT_NEAR(r.psi_min, -0.103423, 0.01 * 0.103423);
}

TEST(CavityValidate, Re100AdaptiveTo128AgreesWithGhiaOnHalfTheLeaves) {
  // the wavelet criterion on u between levels 4 and 7, tolerance 3e-3, every 5 steps
  cavity::Settings s;
  s.re = 100.0;
  s.level = 7;
  s.min_level = 4;
  s.tolerance = 3e-3;
  const auto r = cavity::run(s);
  ASSERT_TRUE(r.steady);
  const auto [du, dv] = cavity::ghia_deviation(r, QF_REFERENCE_DIR, 100.0);
  std::printf(
      "%ld steps, %.1f s, %.0f leaves on average (%lld at the end); deviation u %.4f, v %.4f; psi_min "
      "%.6f at (%.4f, %.4f)\n",
      r.steps, r.seconds, r.mean_leaves, static_cast<long long>(r.leaves), du, dv, r.psi_min, r.psi_min_x,
      r.psi_min_y);
  EXPECT_LE(du, 0.01);
  EXPECT_LE(dv, 0.01);
  EXPECT_NEAR(r.psi_min, -0.103423, 0.01 * 0.103423);
  EXPECT_LE(r.mean_leaves, 0.5 * 128 * 128);
}
