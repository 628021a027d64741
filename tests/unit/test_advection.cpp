// Bell-Colella-Glaz advection: second order for a smooth bump carried across a periodic box
// and back, the integral conserved to round-off and a constant kept constant by a
// divergence-free rotation on an adaptive tree, the same bits on 1 and 2 threads.
#include <quadflow/ns/advection.hpp>
#include <quadflow/tree/iterate.hpp>

#include "refine.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>

namespace {

constexpr double pi = M_PI;

/// a bump of width 0.2 around (0.5, 0.5), and its periodic images
double bump(double x, double y) {
  double s = 0.0;
  for (int a = -1; a <= 1; ++a)
    for (int b = -1; b <= 1; ++b)
      s += std::exp(-(std::pow(x - 0.5 + a, 2) + std::pow(y - 0.5 + b, 2)) / 0.04);
  return s;
}

/// L1 and max errors after carrying the bump once across the periodic unit box at velocity
/// (1, 1) on a uniform level-L grid, Courant number 0.4
std::pair<double, double> translate(int level) {
  qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 1, 1, true, true}, {8, level});
  refine(t, level, level, [](double, double) { return false; });
  auto uf = t.add_face_vector("uf");
  auto s = t.add_scalar("s");
  std::fill(t.data(uf).begin(), t.data(uf).end(), 1.0);
  for (const auto b : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) t.at(s, b, i, j) = bump(t.x(b, i), t.y(b, j));
  qf::Advection advection(t, uf);
  const double h = 1.0 / (1 << level);
  const int steps = static_cast<int>(std::ceil(1.0 / (0.4 * h)));
  const double dt = 1.0 / steps;
  for (int n = 0; n < steps; ++n) advection.advect(s, dt);
  double l1 = 0.0, linf = 0.0;
  for (const auto b : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) {
        const double e = std::abs(t.at(s, b, i, j) - bump(t.x(b, i), t.y(b, j)));
        l1 += e * h * h;
        linf = std::max(linf, e);
      }
  return {l1, linf};
}

/// A rotation in the closed unit box from the streamfunction psi = sin^2(pi x) sin^2(pi y),
/// face by face as differences of psi at the faces' ends: divergence-free on every leaf to
/// round-off, also across resolution jumps.
void rotation(qf::Tree& t, qf::FaceVector uf) {
  const auto psi = [](double x, double y) { return std::pow(std::sin(pi * x) * std::sin(pi * y), 2); };
  for (const auto b : t.leaves()) {
    const double h = t.h(b);
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i <= 8; ++i) {
        const double x = t.x(b, i) - 0.5 * h, y = t.y(b, j);
        t.face_x(uf, b)[i + j * 9] = (psi(x, y + 0.5 * h) - psi(x, y - 0.5 * h)) / h;
      }
    for (int j = 0; j <= 8; ++j)
      for (int i = 0; i < 8; ++i) {
        const double x = t.x(b, i), y = t.y(b, j) - 0.5 * h;
        t.face_y(uf, b)[i + j * 8] = -(psi(x + 0.5 * h, y) - psi(x - 0.5 * h, y)) / h;
      }
  }
  t.sync_faces(uf);
}

} // namespace

TEST(Advection, TranslationIsSecondOrder) {
  // 64^2, 128^2, 256^2: L1 errors measured 4.5e-4 and 1.1e-4 at the two finer, order 2.00
  // and 2.01; the max norm converges at 1.51 and 1.53 (the limiter clips the bump's top,
  // the expected first order in a shrinking region around the extremum)
  auto previous = translate(6);
  for (int level = 7; level <= 8; ++level) {
    const auto now = translate(level);
    const double order1 = std::log2(previous.first / now.first),
                 orderinf = std::log2(previous.second / now.second);
    std::printf("level %d: L1 %.3e (order %.2f), max %.3e (order %.2f)\n", level, now.first, order1,
                now.second, orderinf);
    EXPECT_GE(order1, 1.8) << "level " << level;
    EXPECT_GE(orderinf, 1.4) << "level " << level;
    previous = now;
  }
}

TEST(Advection, ConservesAndKeepsConstantsOnAnAdaptiveTree) {
  // a rotation on a level-5 tree two levels finer in a disk; 200 steps at Courant 0.4:
  // the bump's integral kept to 1e-13 relative, a constant kept to 1e-13
  qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 1, 1}, {8, 7});
  refine(t, 5, 7, [](double x, double y) { return std::hypot(x - 0.35, y - 0.5) < 0.2; });
  auto uf = t.add_face_vector("uf");
  auto s = t.add_scalar("s");
  auto one = t.add_scalar("one");
  rotation(t, uf);
  for (const auto b : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) {
        t.at(s, b, i, j) = std::exp(-(std::pow(t.x(b, i) - 0.35, 2) + std::pow(t.y(b, j) - 0.5, 2)) / 0.005);
        t.at(one, b, i, j) = 1.0;
      }
  for (auto side : {qf::Side::left, qf::Side::right, qf::Side::bottom, qf::Side::top}) {
    t.set_bc(s, side, qf::neumann(0.0));
    t.set_bc(one, side, qf::neumann(0.0));
  }
  qf::Advection advection(t, uf);
  std::vector<double> scratch;
  const double before = qf::integral(t, s, scratch);
  const double dt = advection.max_dt(0.4);
  for (int n = 0; n < 200; ++n) {
    advection.advect(s, dt);
    advection.advect(one, dt);
  }
  const double after = qf::integral(t, s, scratch);
  double drift = 0.0;
  for (const auto b : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) drift = std::max(drift, std::abs(t.at(one, b, i, j) - 1.0));
  std::printf("integral %.15e -> %.15e (relative change %.1e), constant drift %.1e\n", before, after,
              std::abs(after - before) / before, drift);
  EXPECT_LE(std::abs(after - before), 1e-13 * before);
  EXPECT_LE(drift, 1e-13);
}

TEST(Advection, SameBitsOnOneAndTwoThreads) {
  auto run = [](int threads) {
    omp_set_num_threads(threads);
    qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 1, 1}, {8, 7});
    refine(t, 5, 7, [](double x, double y) { return std::hypot(x - 0.35, y - 0.5) < 0.2; });
    auto uf = t.add_face_vector("uf");
    auto s = t.add_scalar("s");
    rotation(t, uf);
    for (const auto b : t.leaves())
      for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 8; ++i) t.at(s, b, i, j) = std::sin(7 * t.x(b, i)) * t.y(b, j);
    qf::Advection advection(t, uf);
    for (int n = 0; n < 20; ++n) advection.advect(s, advection.max_dt(0.4));
    return t.data(s);
  };
  const int threads = omp_get_max_threads();
  const auto one = run(1), two = run(2);
  omp_set_num_threads(threads);
  ASSERT_EQ(one.size(), two.size());
  EXPECT_EQ(std::memcmp(one.data(), two.data(), one.size() * sizeof(double)), 0);
}
