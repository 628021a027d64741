// Split PLIC advection of a volume fraction: the fraction's inter-grid transfer, a disk
// carried across a periodic box and back, the reversed vortex (Popinet's `reversed` case of
// Gerris and Basilisk, examples/reversed/reversed_case.hpp) on uniform grids and on a tree
// with resolution jumps, and the exact volume budget with a boundary outflow and a
// divergent velocity.
#include "../../examples/reversed/reversed_case.hpp"

#include <quadflow/tree/iterate.hpp>

#include "refine.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <vector>

namespace {

using reversed::circle_fraction;
using reversed::compare;
using reversed::leaf_values;
using reversed::set_circle;

/// The reversed vortex on t, with its figures printed.
reversed::Result run_reversed(qf::Tree& t, double cfl = 0.5, const reversed::Adaptive* adaptive = nullptr) {
  const auto r = reversed::run(t, cfl, adaptive);
  std::printf(
      "reversed: %lld leaf cells (at most %lld, mean %.0f), %lld steps, %.2f s: L1 %.4e, volume %.3e "
      "relative, "
      "c in [%.3e, 1 + %.3e], worst excess %.3e, budget residual %.3e, divergence term %.3e, clamped %.3e\n",
      static_cast<long long>(r.leaves), static_cast<long long>(r.max_leaves), r.mean_leaves,
      static_cast<long long>(r.steps), r.seconds, r.l1_error, r.volume_error, r.c_min, r.c_max - 1.0,
      r.total.worst_excess, r.worst_residual, r.total.divergence, r.total.clamped);
  return r;
}

reversed::Result reversed_uniform(int level, double cfl = 0.5) {
  qf::Tree t(reversed::box(), {8, level});
  refine(t, level, level, [](double, double) { return false; });
  return run_reversed(t, cfl);
}

/// The uniform run at Courant number 1/2, once per level for all the tests that compare
/// with it.
const reversed::Result& uniform_twin(int level) {
  static std::map<int, reversed::Result> runs;
  auto it = runs.find(level);
  if (it == runs.end()) it = runs.emplace(level, reversed_uniform(level)).first;
  return it->second;
}

void expect_conserved(const reversed::Result& r) {
  EXPECT_LT(r.volume_error, 1e-12);
  EXPECT_GE(r.c_min, -1e-12);
  EXPECT_LE(r.c_max, 1.0 + 1e-12);
  EXPECT_LT(r.total.worst_excess, 1e-12);
  EXPECT_LT(r.worst_residual, 1e-14);
}

} // namespace

// ---- inter-grid ---------------------------------------------------------------------------

TEST(VofInterGrid, ChildrenKeepTheParentsVolumeAndBounds) {
  // every 3 x 3 block of a circle's fractions on a 16 x 16 grid
  const int n = 16, s = n;
  std::vector<double> c(n * n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      c[i + j * s] = circle_fraction((i + 0.5) / n, (j + 0.5) / n, 1.0 / n, 0.52, 0.47, 0.31);
  int cut = 0;
  for (int j = 1; j < n - 1; ++j)
    for (int i = 1; i < n - 1; ++i) {
      const double* p = &c[i + j * s];
      double sum = 0.0;
      for (int sy = -1; sy <= 1; sy += 2)
        for (int sx = -1; sx <= 1; sx += 2) {
          const double v = qf::vof::prolong_fraction(p, s, sx, sy);
          EXPECT_GE(v, 0.0);
          EXPECT_LE(v, 1.0);
          sum += v;
        }
      EXPECT_NEAR(0.25 * sum, p[0], 1e-15);
      cut += p[0] > 0.0 && p[0] < 1.0;
    }
  EXPECT_GT(cut, 20);
}

class VofBlock : public testing::TestWithParam<int> {};
INSTANTIATE_TEST_SUITE_P(BlockSizes, VofBlock, testing::Values(2, 8));

TEST_P(VofBlock, RefineThenCoarsenKeepsVolume) {
  qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 1, 1, false, false}, {GetParam(), 7});
  refine(t, 5, 5, [](double, double) { return false; });
  auto c = t.add_scalar("c", qf::vof::intergrid_fraction());
  set_circle(t, c, {0.5, 0.5, 0.3});
  std::vector<double> scratch;
  const double v0 = qf::integral(t, c, scratch);
  const auto before = leaf_values(t, c);
  const auto blocks0 = t.leaves().size();
  // refine a band crossing the interface twice (two levels: resolution jumps of 2 and 4)
  refine(t, 5, 7, [](double x, double) { return x > 0.3 && x < 0.6; });
  ASSERT_GT(t.leaves().size(), blocks0);
  const double v1 = qf::integral(t, c, scratch);
  EXPECT_NEAR(v1, v0, 1e-12 * v0);
  double lo = 1.0, hi = 0.0;
  for (const double v : leaf_values(t, c)) lo = std::min(lo, v), hi = std::max(hi, v);
  EXPECT_GE(lo, 0.0);
  EXPECT_LE(hi, 1.0);
  // coarsen back, one level per call
  for (int k = 0; k < 4; ++k)
    t.adapt_cells([&](std::int32_t b, int, int) {
      return t.level(b) > 5 ? qf::Decision::coarsen : qf::Decision::keep;
    });
  ASSERT_EQ(t.leaves().size(), blocks0);
  EXPECT_NEAR(qf::integral(t, c, scratch), v0, 1e-12 * v0);
  const auto after = leaf_values(t, c);
  double worst = 0.0;
  for (std::size_t k = 0; k < after.size(); ++k) worst = std::max(worst, std::abs(after[k] - before[k]));
  std::printf("refine and coarsen back: volume %.3e relative after refining, cells within %.3e\n",
              std::abs(v1 - v0) / v0, worst);
  EXPECT_LT(worst, 1e-14);
}

// ---- translation ----------------------------------------------------------------------------

TEST(Vof, TranslatedDiskComesBack) {
  // velocity (1, 1/2) for t = 2 in the periodic unit box: twice across in x, once in y
  const int level = 6;
  qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 1, 1, true, true}, {8, level});
  refine(t, level, level, [](double, double) { return false; });
  auto c = t.add_scalar("c");
  auto uf = t.add_face_vector("uf");
  const int B = t.block_size();
  for (const auto b : t.leaves()) {
    for (int f = 0; f < B * (B + 1); ++f) t.face_x(uf, b)[f] = 1.0, t.face_y(uf, b)[f] = 0.5;
  }
  set_circle(t, c, {0.5, 0.5, 0.2}, 1.0);
  const auto c0 = leaf_values(t, c);
  qf::vof::PlicAdvection vof(t, c, uf);
  const double v0 = vof.volume();
  const int steps = static_cast<int>(std::ceil(2.0 / vof.max_dt(0.5)));
  const double dt = 2.0 / steps;
  double worst_residual = 0.0;
  for (int n = 0; n < steps; ++n)
    worst_residual = std::max(worst_residual, std::abs(vof.step(dt).residual()));
  const auto s = compare(t, c, c0);
  const double dv = std::abs(vof.volume() - v0) / v0;
  std::printf(
      "translation 64^2, %d steps: L1 %.4e (of volume %.4e), volume %.3e relative, c in [%.3e, 1 + %.3e], "
      "divergence term %.3e\n",
      steps, s.l1, v0, dv, s.lo, s.hi - 1.0, vof.total().divergence);
  EXPECT_LT(dv, 1e-12);
  EXPECT_GE(s.lo, -1e-12);
  EXPECT_LE(s.hi, 1.0 + 1e-12);
  EXPECT_LT(vof.total().worst_excess, 1e-12);
  EXPECT_LT(worst_residual, 1e-14);
  EXPECT_EQ(vof.total().divergence, 0.0); // uniform velocity: no correction at all
  // measured 3.58e-4 (0.3% of the disk's volume) after 256 steps, at the scheme's 64^2
  // resolution of the interface; the gate leaves about 3x
  EXPECT_LT(s.l1, 1e-3);
}

// ---- the exact budget ------------------------------------------------------------------------

TEST(Vof, BudgetWithOutflowAndDivergence) {
  // a disk carried out of the closed unit box through its right side by u = 0.6 + 0.4 x,
  // v = 0.2 y (div u = 0.6): the boundary and divergence terms are both large
  const int level = 5;
  qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 1, 1, false, false}, {8, level});
  refine(t, level, level, [](double, double) { return false; });
  auto c = t.add_scalar("c");
  auto uf = t.add_face_vector("uf");
  const int B = t.block_size();
  for (const auto b : t.leaves()) {
    const double h = t.h(b);
    for (int j = 0; j < B; ++j)
      for (int i = 0; i <= B; ++i) t.face_x(uf, b)[i + j * (B + 1)] = 0.6 + 0.4 * (t.x(b, i) - 0.5 * h);
    for (int j = 0; j <= B; ++j)
      for (int i = 0; i < B; ++i) t.face_y(uf, b)[i + j * B] = 0.2 * (t.y(b, j) - 0.5 * h);
  }
  t.sync_faces(uf);
  set_circle(t, c, {0.6, 0.45, 0.25});
  qf::vof::PlicAdvection vof(t, c, uf);
  const double v0 = vof.volume();
  const double dt = vof.max_dt(0.5);
  double worst_residual = 0.0;
  for (int n = 0; n < 40; ++n) worst_residual = std::max(worst_residual, std::abs(vof.step(dt).residual()));
  const auto& tot = vof.total();
  const double dv = vof.volume() - v0;
  std::printf(
      "budget: volume %.6f -> %.6f, out %.6f, divergence term %.6f, clamped %.3e, residual %.3e / step, "
      "%.3e total\n",
      v0, vof.volume(), tot.boundary, tot.divergence, tot.clamped, worst_residual,
      dv - (-tot.boundary + tot.divergence + tot.clamped));
  EXPECT_GT(tot.boundary, 0.05);
  EXPECT_GT(std::abs(tot.divergence), 0.01);
  EXPECT_LT(worst_residual, 1e-15);
  EXPECT_NEAR(dv, -tot.boundary + tot.divergence + tot.clamped, 1e-14);
  EXPECT_NEAR(tot.change, dv, 1e-14);
  EXPECT_LT(tot.worst_excess, 1e-12);
}

// ---- the reversed vortex -----------------------------------------------------------------------

// Published (Gerris/Basilisk, tests/reference/README.md): L1 5.73e-2 (32^2), 9.88e-3 (64^2),
// 1.22e-3 (128^2); adaptive 5.56e-2, 1.10e-2, 1.83e-3. Measured here (the velocity at each
// step's midpoint, Courant number 1/2, the disk from the corner levelset as reversed.c
// sets it): 5.92e-2, 1.008e-2, 1.085e-3 uniform (4.08e-4 at 256^2). The uniform gates are
// the issue's: at 32^2 the thin filament is under-resolved and the error moves by +-3% with
// the discrete choices alone (the velocity at the step's start or midpoint, the steps
// landing on T/4 or not, exact or levelset fractions: 5.9e-2 to 6.4e-2, Basilisk's
// 5.73e-2 within that spread), so that gate has a 1.3% margin only; 64^2 and 128^2 have 8%
// and 22%. Volume: measured 1e-14 to 6e-14 relative (round-off over 900 to 3700 steps),
// bounds: no excursion beyond 2.2e-16 (clamped), the budget closes to 4e-18 per step.
TEST(VofReversed, Uniform32) {
  const auto& r = uniform_twin(5);
  expect_conserved(r);
  EXPECT_LT(r.l1_error, 6.0e-2);
}

TEST(VofReversed, Uniform64) {
  const auto& r = uniform_twin(6);
  expect_conserved(r);
  EXPECT_LT(r.l1_error, 1.1e-2);
}

TEST(VofReversed, Uniform128) {
  const auto& r = uniform_twin(7);
  expect_conserved(r);
  EXPECT_LT(r.l1_error, 1.4e-3);
}

TEST(VofReversed, AdaptiveBand) {
  // level 6 on the left half of the box (where the circle starts and much of its path
  // runs), level 5 on the right: the interface crosses the resolution jump at x = 0 all
  // the way. Measured L1 5.45e-2: the coarse half holds the stretched filament at the
  // resolution of the 32^2 case, whose gate this is.
  qf::Tree t(reversed::box(), {8, 6});
  refine(t, 5, 6, [](double x, double) { return x < 0.0; });
  ASSERT_EQ(t.leaf_cells(), 32 * 16 + 64 * 32);
  const auto r = run_reversed(t);
  expect_conserved(r);
  EXPECT_LT(r.l1_error, 6.0e-2);
}

/// Wavelet adaptivity on c every step, tolerance 5e-3, levels max - 2 to max (the
/// reference's adaptive case), blocks of block_size x block_size cells.
reversed::Result reversed_wavelet(int max_level, int block_size) {
  qf::Tree t(reversed::box(), {block_size, max_level});
  reversed::Adaptive a;
  a.tolerance = 5e-3;
  a.params.min_level = std::max(3, max_level - 2);
  a.params.max_level = max_level;
  const auto r = run_reversed(t, 0.5, &a);
  expect_conserved(r);
  return r;
}

// The gates: the adaptive error at most 1.6 times the uniform one at the same
// finest level, with at most 60% of its leaves at 64^2 and a quarter at 128^2 (as means
// over the steps), on the cell tree (blocks of 2 x 2 cells, Basilisk's granularity).
// Measured: 32^2 5.654e-2 (uniform 5.924e-2) on 50% of the leaves; 64^2 1.046e-2 (1.008e-2)
// on 33%; 128^2 1.349e-3 (1.085e-3, ratio 1.24) on 19.4%, 4.0 s.
// Blocks of 4 x 4 cells keep the error (32^2 5.912e-2, 64^2 1.159e-2, 128^2 1.216e-3) on
// more leaves (73%, 52%, 31.5%: the band of finest blocks along the interface is one to
// two blocks wide where the cell tree needs two or three cells) in less time (2.9 s at
// 128^2: a 2 x 2 block pays its ghost ring and its per-block work for 4 cells): their
// error gate is checked, their leaf count is what it is.
TEST(VofReversed, Wavelet32) {
  const auto& u = uniform_twin(5);
  EXPECT_LT(reversed_wavelet(5, 2).l1_error, 1.6 * u.l1_error);
}
TEST(VofReversed, Wavelet64) {
  const auto& u = uniform_twin(6);
  const auto r = reversed_wavelet(6, 2);
  EXPECT_LT(r.l1_error, 1.6 * u.l1_error);
  EXPECT_LT(r.mean_leaves, 0.6 * u.mean_leaves);
  EXPECT_LT(reversed_wavelet(6, 4).l1_error, 1.6 * u.l1_error);
}
TEST(VofReversed, Wavelet128) {
  const auto& u = uniform_twin(7);
  const auto r = reversed_wavelet(7, 2);
  EXPECT_LT(r.l1_error, 1.6 * u.l1_error);
  EXPECT_LT(r.l1_error, 1.4e-3);
  EXPECT_LT(r.mean_leaves, 0.25 * u.mean_leaves);
  const auto r4 = reversed_wavelet(7, 4);
  EXPECT_LT(r4.l1_error, 1.6 * u.l1_error);
  EXPECT_LT(r4.l1_error, 1.4e-3);
}

// ---- tracers -----------------------------------------------------------------------------------

// Stripes of concentration 1 and 0 carried with the disk through the reversed vortex: the
// tracer's amount is conserved like the volume (its budget closes the same way), and it
// stays within 0 <= t <= c (the concentration within [0, 1]).
TEST(VofTracer, ReversedStripes) {
  for (const int block : {8, 4, 2}) { // uniform, adapted, adapted on the cell tree
    const bool adaptive = block < 8;
    qf::Tree t(reversed::box(), {block, 6});
    if (!adaptive) refine(t, 6, 6, [](double, double) { return false; });
    reversed::Adaptive a;
    a.tolerance = 5e-3;
    a.params.min_level = 4;
    a.params.max_level = 6;
    const auto r = reversed::run(t, 0.5, adaptive ? &a : nullptr, true);
    std::printf("stripes (%s 64^2, blocks of %d): amount %.3e relative, excess over [0, c] %.3e, L1 %.4e\n",
                adaptive ? "adaptive" : "uniform", block, r.tracer_error, r.tracer_excess, r.l1_error);
    EXPECT_LT(r.tracer_error, 1e-12);
    EXPECT_LT(r.tracer_excess, 1e-12);
  }
}

// A uniform concentration stays uniform: t = 0.7 c after the translation of a disk across
// a resolution jump, to round-off, for a tracer of the fluid and one of the other phase.
TEST(VofTracer, UniformConcentration) {
  qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 1, 1, true, true}, {8, 6});
  refine(t, 5, 6, [](double x, double) { return x < 0.5; });
  auto c = t.add_scalar("c");
  auto fluid = t.add_scalar("fluid"), air = t.add_scalar("air");
  auto uf = t.add_face_vector("uf");
  set_circle(t, c, {0.4, 0.45, 0.2}, 1.0);
  reversed::from_streamfunction(t, uf, [](double x, double y) { return -0.6 * y + 0.3 * x; });
  const int B = t.block_size();
  auto each = [&](auto&& f) {
    for (const auto b : t.leaves())
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i) f(b, i, j);
  };
  each([&](std::int32_t b, int i, int j) {
    t.at(fluid, b, i, j) = 0.7 * t.at(c, b, i, j);
    t.at(air, b, i, j) = 0.3 * (1.0 - t.at(c, b, i, j));
  });
  qf::vof::PlicAdvection vof(t, c, uf);
  const int kf = vof.add_tracer(fluid), ka = vof.add_tracer(air, true);
  const double a0 = vof.tracer_amount(kf), b0 = vof.tracer_amount(ka);
  const double dt = vof.max_dt(0.5);
  for (int n = 0; n < 200; ++n) vof.step(dt);
  double worst = 0.0;
  each([&](std::int32_t b, int i, int j) {
    const double f = t.at(c, b, i, j);
    worst = std::max(
        {worst, std::abs(t.at(fluid, b, i, j) - 0.7 * f), std::abs(t.at(air, b, i, j) - 0.3 * (1 - f))});
  });
  std::printf(
      "uniform concentrations, 200 steps across a jump: |t - phi c| <= %.3e, amounts %.3e %.3e relative\n",
      worst, std::abs(vof.tracer_amount(kf) - a0) / a0, std::abs(vof.tracer_amount(ka) - b0) / b0);
  EXPECT_LT(worst, 1e-13);
  EXPECT_LT(std::abs(vof.tracer_amount(kf) - a0) / a0, 1e-12);
  EXPECT_LT(std::abs(vof.tracer_amount(ka) - b0) / b0, 1e-12);
  EXPECT_LT(std::abs(vof.tracer_total(kf).residual()), 1e-14);
}

// ---- open sides ------------------------------------------------------------------------------

// A layer of fluid touching the open top, carried down and out through the open bottom
// (periodic in x, u = (0, -1)): with air as the top's inflow fraction the box empties, and
// the gauges on the two halves of the bottom measure half the volume each, the budget's
// boundary term all of it; with the ghosts' own fractions (Neumann) fluid keeps entering.
TEST(VofBoundary, OutflowGaugesAndAirInflow) {
  for (const bool air : {true, false}) {
    qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 1, 1, true, false}, {8, 5});
    refine(t, 5, 5, [](double, double) { return false; });
    auto c = t.add_scalar("c");
    auto uf = t.add_face_vector("uf");
    const int B = t.block_size();
    for (const auto b : t.leaves())
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i) {
          const double y0 = t.y(b, j) - 0.5 * t.h(b), y1 = y0 + t.h(b);
          t.at(c, b, i, j) = std::clamp((y1 - 0.61) / (y1 - y0), 0.0, 1.0);
        }
    reversed::from_streamfunction(t, uf, [](double x, double) { return -x; });
    qf::vof::PlicAdvection vof(t, c, uf);
    if (air) vof.set_inflow(qf::Side::top, 0.0);
    const int left = vof.add_gauge(qf::Side::bottom, 0.0, 0.5),
              right = vof.add_gauge(qf::Side::bottom, 0.5, 1.0);
    const double v0 = vof.volume(), dt = vof.max_dt(0.5);
    for (int n = 0; n < 70; ++n) vof.step(dt); // 70 steps of 1/64: the layer's 0.39 is out
    const auto& tot = vof.total();
    std::printf("%s: volume %.3e of %.3e left, gauges %.15f %.15f, budget boundary %.15f, residual %.2e\n",
                air ? "air enters the top" : "the top's ghosts enter", vof.volume(), v0,
                vof.gauge_volume(left), vof.gauge_volume(right), tot.boundary, tot.residual());
    EXPECT_LT(std::abs(tot.residual()), 1e-15);
    if (air) {
      EXPECT_LT(vof.volume(), 1e-15);
      EXPECT_NEAR(vof.gauge_volume(left), 0.5 * v0, 1e-15);
      EXPECT_NEAR(vof.gauge_volume(right), 0.5 * v0, 1e-15);
      EXPECT_NEAR(tot.boundary, v0, 1e-15);
    } else {
      EXPECT_GT(vof.volume(), 0.5); // fluid came in through the top all the time
    }
  }
}
