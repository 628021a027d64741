// The approximate projection: face velocities divergence-free to the pressure solve's
// tolerance on an adaptive tree (next to resolution jumps too), a discretely solenoidal
// field left as it is, and two fluids of density ratio 1e3 at rest brought back to rest
// (balanced gravity and pressure gradient) across a resolution jump.
#include <quadflow/ns/projection.hpp>
#include <quadflow/tree/iterate.hpp>

#include "refine.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>

namespace {

using qf::Side;
constexpr double pi = M_PI;

/// uf on every face of every leaf from the normal component of (U, V) at face centres;
/// the faces on the sides of the box are walls (0).
void set_faces(qf::Tree& t, qf::FaceVector uf, const std::function<double(double, double)>& U,
               const std::function<double(double, double)>& V) {
  const auto& dom = t.domain();
  const int B = t.block_size();
  for (const auto b : t.leaves()) {
    const double h = t.h(b);
    for (int j = 0; j < B; ++j)
      for (int i = 0; i <= B; ++i) {
        const double x = t.x(b, i) - 0.5 * h, y = t.y(b, j);
        const bool wall = std::abs(x - dom.x0) < 1e-12 || std::abs(x - dom.x0 - dom.width()) < 1e-12;
        t.face_x(uf, b)[i + j * (B + 1)] = wall ? 0.0 : U(x, y);
      }
    for (int j = 0; j <= B; ++j)
      for (int i = 0; i < B; ++i) {
        const double x = t.x(b, i), y = t.y(b, j) - 0.5 * h;
        const bool wall = std::abs(y - dom.y0) < 1e-12 || std::abs(y - dom.y0 - dom.height()) < 1e-12;
        t.face_y(uf, b)[i + j * B] = wall ? 0.0 : V(x, y);
      }
  }
}

double max_face(const qf::Tree& t, qf::FaceVector uf) {
  const int faces = t.block_size() * (t.block_size() + 1);
  double m = 0.0;
  for (const auto b : t.leaves())
    for (int f = 0; f < faces; ++f)
      m = std::max({m, std::abs(t.face_x(uf, b)[f]), std::abs(t.face_y(uf, b)[f])});
  return m;
}

const auto circle_band = [](double x, double y) { return std::abs(std::hypot(x, y) - 0.25) < 0.08; };

} // namespace

class ProjectionBlock : public testing::TestWithParam<int> {};
INSTANTIATE_TEST_SUITE_P(BlockSizes, ProjectionBlock, testing::Values(2, 4, 8));

TEST_P(ProjectionBlock, FaceVelocitiesAreDivergenceFreeAcrossResolutionJumps) {
  // a smooth field that is far from solenoidal, on a level-6 tree two levels finer along a
  // circle, walls all round: after the projection (pressure solve to 1e-10 relative) the
  // divergence on every leaf is below 1e-9 of what it was (measured: 2.4e-11 with blocks of
  // 8 x 8 cells)
  qf::Tree t(qf::Domain{-0.5, -0.5, 1.0, 1, 1}, {GetParam(), 8});
  refine(t, 6, 8, circle_band);
  auto uf = t.add_face_vector("uf");
  auto p = t.add_scalar("p");
  for (auto side : {Side::left, Side::right, Side::bottom, Side::top}) t.set_bc(p, side, qf::neumann(0.0));
  set_faces(
      t, uf, [](double x, double y) { return std::sin(2 * pi * x) * std::cos(pi * y) + x * y; },
      [](double x, double y) { return std::cos(3 * x) * y + 0.5 * x * x; });
  qf::Projection projection(t, uf, p);
  const double before = projection.max_divergence();
  qf::MGParams params;
  params.tolerance = 1e-10;
  const auto st = projection.project(0.01, params);
  const double after = projection.max_divergence();
  std::printf("max |div uf|: %.3e before, %.3e after (%d cycles)\n", before, after, st.cycles);
  EXPECT_TRUE(st.converged);
  EXPECT_GT(before, 1.0);
  EXPECT_LE(after, 1e-9 * before);
}

TEST(Projection, ASolenoidalFieldIsLeftAsItIs) {
  // uf the discrete curl of a streamfunction that vanishes on the walls: its fluxes cancel
  // on every leaf to round-off, coarse faces holding the mean of their fine faces exactly
  // (the discrete divergence is 1e-15 of the velocity), so the projection leaves it as it is
  qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 1, 1}, {8, 8});
  refine(t, 5, 7, [](double x, double y) { return std::hypot(x - 0.5, y - 0.5) < 0.2; });
  auto uf = t.add_face_vector("uf");
  auto p = t.add_scalar("p");
  for (auto side : {Side::left, Side::right, Side::bottom, Side::top}) t.set_bc(p, side, qf::neumann(0.0));
  const auto psi = [](double x, double y) { return std::pow(std::sin(pi * x) * std::sin(pi * y), 2); };
  for (const auto b : t.leaves()) {
    const double h = t.h(b);
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i <= 8; ++i) {
        const double x = t.x(b, i) - 0.5 * h, y = t.y(b, j);
        t.face_x(uf, b)[i + j * 9] = (psi(x, y + 0.5 * h) - psi(x, y - 0.5 * h)) / h; // u = dpsi/dy
      }
    for (int j = 0; j <= 8; ++j)
      for (int i = 0; i < 8; ++i) {
        const double x = t.x(b, i), y = t.y(b, j) - 0.5 * h;
        t.face_y(uf, b)[i + j * 8] = -(psi(x + 0.5 * h, y) - psi(x - 0.5 * h, y)) / h; // v = -dpsi/dx
      }
  }
  qf::Projection projection(t, uf, p);
  const double before = projection.max_divergence();
  auto copy = t.add_face_vector("copy");
  t.data(copy) = t.data(uf);
  qf::MGParams params;
  params.tolerance = 1e-10;
  params.relative = false;
  projection.project(0.01, params);
  double change = 0.0;
  for (std::size_t k = 0; k < t.data(uf).size(); ++k)
    change = std::max(change, std::abs(t.data(uf)[k] - t.data(copy)[k]));
  std::printf("max |div uf| %.3e, largest change %.3e of %.3e\n", before, change, max_face(t, copy));
  EXPECT_LE(before, 1e-10 * max_face(t, copy));
  EXPECT_LE(change, 1e-10 * max_face(t, copy));
}

TEST(Projection, TwoFluidsAtRestStayAtRest) {
  // rho = 1000 below an interface 0.3 of a level-6 cell above a face, 1 above, gravity
  // (0, -1), walls; a band two levels finer above the interface, so that resolution jumps
  // lie in the heavy layer and in the light one: uf* = dt g on the faces, projected with
  // alpha = 1 / rho (the mean of the two cells' 1 / rho on a face). The pressure solve is
  // asked for 1e-7 absolute (its round-off floor is near 4e-9 here: p ~ 400, h ~ 1/256);
  // the velocity left, dt times that residue, must be below 1e-10 (measured 8e-12, with
  // dt g = 1e-2)
  qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 1, 1}, {8, 8});
  const double interface = 0.4 + 0.3 / 64;
  refine(t, 6, 8, [&](double, double y) { return std::abs(y - interface - 0.06) < 0.05; });
  auto uf = t.add_face_vector("uf");
  auto alpha = t.add_face_vector("alpha");
  auto p = t.add_scalar("p");
  for (auto side : {Side::left, Side::right, Side::bottom, Side::top}) t.set_bc(p, side, qf::neumann(0.0));
  const auto rho = [&](double y) { return y < interface ? 1000.0 : 1.0; };
  const double dt = 0.01, g = -1.0;
  for (const auto b : t.leaves()) {
    const double h = t.h(b);
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i <= 8; ++i) t.face_x(alpha, b)[i + j * 9] = 1.0 / rho(t.y(b, j));
    for (int j = 0; j <= 8; ++j)
      for (int i = 0; i < 8; ++i) {
        const double y = t.y(b, j) - 0.5 * h, below = rho(y - 0.5 * h), above = rho(y + 0.5 * h);
        t.face_y(alpha, b)[i + j * 8] = 0.5 * (1.0 / below + 1.0 / above);
      }
  }
  set_faces(
      t, uf, [](double, double) { return 0.0; }, [&](double, double) { return dt * g; });
  qf::Projection projection(t, uf, p, alpha);
  qf::MGParams params;
  params.tolerance = 1e-7;
  params.relative = false;
  const auto st = projection.project(dt, params);
  const double left = max_face(t, uf);
  std::printf("velocity left %.3e of dt g = %.1e (%d cycles, residual %.2e)\n", left, dt * std::abs(g),
              st.cycles, st.residual_after);
  EXPECT_TRUE(st.converged);
  EXPECT_LE(left, 1e-10);
}
