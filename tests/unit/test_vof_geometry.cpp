// PLIC geometry of one cell: the area below a line against the square clipped by the
// half-plane (Sutherland-Hodgman, shoelace), its inverse to round-off with degenerate
// normals, the rectangle fraction against clipping, the normals of a 3 x 3 block (exact for
// shallow straight lines, convergent reconstructions of a circle) and the interface segment.
#include <quadflow/vof/geometry.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

namespace {

using qf::vof::Block3;
using qf::vof::Vec2;

using Polygon = std::vector<Vec2>;

Polygon rectangle(Vec2 lower, Vec2 upper) { return {lower, {upper.x, lower.y}, upper, {lower.x, upper.y}}; }

/// The part of a convex polygon with m . x <= alpha (Sutherland-Hodgman, one half-plane)
Polygon clip_below(const Polygon& p, Vec2 m, double alpha) {
  Polygon out;
  const auto side = [&](Vec2 q) { return m.x * q.x + m.y * q.y - alpha; };
  for (std::size_t k = 0; k < p.size(); ++k) {
    const Vec2 a = p[k], b = p[(k + 1) % p.size()];
    const double sa = side(a), sb = side(b);
    if (sa <= 0.0) out.push_back(a);
    if ((sa < 0.0 && sb > 0.0) || (sa > 0.0 && sb < 0.0)) {
      const double w = sa / (sa - sb);
      out.push_back({a.x + w * (b.x - a.x), a.y + w * (b.y - a.y)});
    }
  }
  return out;
}

/// Relative to the first vertex, so that a small polygon away from the origin keeps its
/// digits
double shoelace(const Polygon& p) {
  double twice = 0.0;
  for (std::size_t k = 1; k + 1 < p.size(); ++k) {
    const Vec2 a{p[k].x - p[0].x, p[k].y - p[0].y}, b{p[k + 1].x - p[0].x, p[k + 1].y - p[0].y};
    twice += a.x * b.y - b.x * a.y;
  }
  return 0.5 * std::abs(twice);
}

const Polygon unit_cell = rectangle({-0.5, -0.5}, {0.5, 0.5});

double clipped_area(Vec2 m, double alpha) { return shoelace(clip_below(unit_cell, m, alpha)); }

/// Normals with every kind of degeneracy, then random ones of random size.
std::vector<Vec2> test_normals(std::mt19937_64& rng, int random_count) {
  std::vector<Vec2> ms = {{1, 0},           {0, 1},          {-1, 0},      {0, -1},       {1, 1},
                          {-1, 1},          {1e-300, 1},     {1, -1e-300}, {-1e-300, -1}, {1e-320, 1},
                          {1e-300, 1e-300}, {1e300, -1e300}, {1e-12, 1},   {1, 1e-8},     {3, -1e-17}};
  std::uniform_real_distribution<double> angle(-M_PI, M_PI), log_size(-3.0, 3.0);
  for (int k = 0; k < random_count; ++k) {
    const double theta = angle(rng), size = std::pow(10.0, log_size(rng));
    ms.push_back({size * std::cos(theta), size * std::sin(theta)});
  }
  return ms;
}

TEST(VofArea, ExactValues) {
  using qf::vof::area;
  EXPECT_EQ(area({1, 0}, 0.2), 0.7);
  EXPECT_EQ(area({-1, 0}, 0.2), 0.7); // the mirror image: the same part
  EXPECT_EQ(area({0, 2}, -0.5), 0.25);
  EXPECT_EQ(area({1, 1}, 0.0), 0.5);
  EXPECT_EQ(area({1, 1}, -0.5), 0.125);
  EXPECT_EQ(area({1, 1}, 0.5), 0.875);
  EXPECT_EQ(area({1, 1}, -1.0), 0.0); // through the corner
  EXPECT_EQ(area({1, 1}, 1.0), 1.0);
  EXPECT_EQ(area({1, -3}, -7.0), 0.0); // the line outside the cell
  EXPECT_EQ(area({1, -3}, 7.0), 1.0);
}

TEST(VofArea, MatchesPolygonClipping) {
  std::mt19937_64 rng(1);
  const auto ms = test_normals(rng, 20000);
  std::uniform_real_distribution<double> offset(-0.6, 0.6);
  double worst = 0.0;
  for (const Vec2 m : ms)
    for (int k = 0; k < 10; ++k) {
      // alpha over the cell and a little beyond it on either side
      const double alpha = offset(rng) * (std::abs(m.x) + std::abs(m.y));
      const double c = qf::vof::area(m, alpha);
      ASSERT_TRUE(c >= 0.0 && c <= 1.0);
      worst = std::max(worst, std::abs(c - clipped_area(m, alpha)));
    }
  std::printf("area vs clipping over %zu lines: max difference %.2e\n", 10 * ms.size(), worst);
  // measured 2.2e-16, one ulp of 1/2: both are exact to round-off
  EXPECT_LT(worst, 2e-15);
}

TEST(VofArea, DegenerateInputsAreFinite) {
  using qf::vof::area;
  const double inf = std::numeric_limits<double>::infinity(), nan = std::nan("");
  EXPECT_EQ(area({0, 0}, 0.3), 1.0); // no line: the half-plane 0 < alpha
  EXPECT_EQ(area({0, 0}, 0.0), 0.0);
  EXPECT_EQ(area({0, 0}, -0.3), 0.0);
  EXPECT_EQ(area({1, 2}, inf), 1.0);
  EXPECT_EQ(area({1, 2}, -inf), 0.0);
  EXPECT_EQ(area({1, 2}, nan), 0.0);
  EXPECT_EQ(area({nan, 1}, 0.1), 1.0); // not a direction: taken as m = 0
  // a vanishing component is the axis-aligned line
  EXPECT_EQ(area({1e-300, 1}, 0.1), area({0, 1}, 0.1));
  EXPECT_EQ(area({1e-320, -1}, 0.1), area({0, -1}, 0.1));
  EXPECT_NEAR(area({1e-300, 1e-300}, 0.0), 0.5, 1e-16);
  EXPECT_NEAR(area({1e-300, 1e-300}, -0.5e-300), 0.125, 1e-16);
  EXPECT_NEAR(area({1e300, 1e300}, -0.5e300), 0.125, 1e-16);
}

TEST(VofLineAlpha, InvertsArea) {
  std::mt19937_64 rng(2);
  const auto ms = test_normals(rng, 20000);
  std::uniform_real_distribution<double> fraction(0.0, 1.0);
  const std::vector<double> special = {0.0, 1.0, 0.5, 1e-300, 1e-17, 1.0 - 0x1p-53, 0.125, 1.0 - 1e-12};
  double worst = 0.0;
  std::size_t count = 0;
  for (const Vec2 m : ms) {
    std::vector<double> cs = special;
    for (int k = 0; k < 20; ++k) cs.push_back(fraction(rng));
    for (const double c : cs) {
      const double alpha = qf::vof::line_alpha(c, m);
      ASSERT_TRUE(std::isfinite(alpha));
      // the line meets the closed cell
      ASSERT_LE(std::abs(alpha), 0.5 * (std::abs(m.x) + std::abs(m.y)) * (1.0 + 1e-15));
      worst = std::max(worst, std::abs(qf::vof::area(m, alpha) - c));
      ++count;
    }
  }
  std::printf("area(line_alpha(c)) - c over %zu pairs: max %.2e\n", count, worst);
  // measured 2.2e-16 (one ulp of 1/2); the bound 1e-14 leaves a factor 45
  EXPECT_LT(worst, 1e-14);
}

TEST(VofLineAlpha, ClampsAndIsFinite) {
  using qf::vof::line_alpha;
  const Vec2 m{0.3, -0.7};
  EXPECT_EQ(line_alpha(-0.5, m), line_alpha(0.0, m));
  EXPECT_EQ(line_alpha(1.5, m), line_alpha(1.0, m));
  EXPECT_EQ(line_alpha(std::nan(""), m), line_alpha(0.0, m));
  // c = 0 and 1: the line touching the cell at a corner
  EXPECT_DOUBLE_EQ(line_alpha(0.0, m), -0.5);
  EXPECT_DOUBLE_EQ(line_alpha(1.0, m), 0.5);
  EXPECT_EQ(line_alpha(0.5, m), 0.0);
  EXPECT_EQ(line_alpha(0.3, {0, 0}), 0.0); // no direction
  EXPECT_EQ(line_alpha(0.3, {std::nan(""), 1}), 0.0);
  EXPECT_DOUBLE_EQ(line_alpha(0.3, {0, 1}), -0.2);
  EXPECT_DOUBLE_EQ(line_alpha(0.3, {-1e-300, 1}), -0.2);
}

TEST(VofRectangle, MatchesPolygonClipping) {
  std::mt19937_64 rng(3);
  const auto ms = test_normals(rng, 20000);
  std::uniform_real_distribution<double> unit(0.0, 1.0), offset(-0.6, 0.6);
  double worst = 0.0;
  for (const Vec2 m : ms)
    for (int k = 0; k < 4; ++k) {
      const double alpha = offset(rng) * (std::abs(m.x) + std::abs(m.y));
      // a random rectangle of the cell (sides at least 1e-3), and the swept one of an x sweep
      const double x0 = unit(rng) - 0.5, x1 = unit(rng) - 0.5, y0 = unit(rng) - 0.5, y1 = unit(rng) - 0.5;
      const Vec2 lower{std::min(x0, x1), std::min(y0, y1)};
      const Vec2 upper{std::max(std::max(x0, x1), lower.x + 1e-3),
                       std::max(std::max(y0, y1), lower.y + 1e-3)};
      const double un = 0.5 * unit(rng) + 1e-3;
      for (const auto& [a, b] : {std::pair{lower, upper}, std::pair{Vec2{0.5 - un, -0.5}, Vec2{0.5, 0.5}}}) {
        const double fraction = qf::vof::rectangle_fraction(m, alpha, a, b);
        const double exact = shoelace(clip_below(rectangle(a, b), m, alpha)) / ((b.x - a.x) * (b.y - a.y));
        ASSERT_TRUE(fraction >= 0.0 && fraction <= 1.0);
        worst = std::max(worst, std::abs(fraction - exact));
      }
    }
  std::printf("rectangle fraction vs clipping: max difference %.2e\n", worst);
  // measured 4.5e-15: the fraction of a rectangle of side w moves by 1/w per unit shift of
  // the line, so the round-off of the line's offset in the rectangle's frame (1e-16 of
  // the cell) becomes up to 1e-13 for the sides of 1e-3 here, in either computation
  EXPECT_LT(worst, 5e-14);
}

TEST(VofRectangle, DegenerateRectangles) {
  // a rectangle of zero width is a segment, of zero size a point: the fraction of it below
  const Vec2 m{1, 1};
  EXPECT_DOUBLE_EQ(qf::vof::rectangle_fraction(m, 0.0, {0.25, -0.5}, {0.25, 0.5}), 0.25);
  EXPECT_EQ(qf::vof::rectangle_fraction(m, 0.0, {0.1, 0.1}, {0.1, 0.1}), 0.0);
  EXPECT_EQ(qf::vof::rectangle_fraction(m, 0.0, {-0.1, -0.1}, {-0.1, -0.1}), 1.0);
  // the whole cell is the cell's area; corners given in either order
  EXPECT_EQ(qf::vof::rectangle_fraction(m, 0.2, {-0.5, -0.5}, {0.5, 0.5}), qf::vof::area(m, 0.2));
  EXPECT_EQ(qf::vof::rectangle_fraction(m, 0.2, {0.5, 0.5}, {-0.5, -0.5}), qf::vof::area(m, 0.2));
}

/// The fractions of the 3 x 3 block around the cell for the line m . x = alpha.
Block3 sample_line(Vec2 m, double alpha) {
  Block3 c{};
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) c[j][i] = qf::vof::area(m, alpha - m.x * (i - 1) - m.y * (j - 1));
  return c;
}

double l1_distance(Vec2 a, Vec2 b) { return std::abs(a.x - b.x) + std::abs(a.y - b.y); }

TEST(VofNormal, ExactForShallowLines) {
  // y = k x + d with |k| <= 1/2, fluid below, in the eight orientations (x and y swapped,
  // either sign): lines through the middle cell, which it cuts
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  double worst_mixed = 0.0, worst_centred = 0.0, worst_youngs = 0.0;
  int lines = 0;
  for (int n = 0; n < 40000; ++n) {
    const double k = 0.5 * unit(rng), d = 0.5 * (1.0 + std::abs(k)) * unit(rng);
    Vec2 m{-k, 1.0};
    if (n & 1) std::swap(m.x, m.y);
    if (n & 2) m.x = -m.x;
    if (n & 4) m.y = -m.y;
    const Block3 c = sample_line(m, d);
    if (!(c[1][1] > 0.0 && c[1][1] < 1.0)) continue;
    const double scale = std::abs(m.x) + std::abs(m.y);
    const Vec2 exact{m.x / scale, m.y / scale};
    worst_mixed = std::max(worst_mixed, l1_distance(qf::vof::mixed_normal(c), exact));
    worst_centred = std::max(worst_centred, l1_distance(qf::vof::centred_normal(c), exact));
    worst_youngs = std::max(worst_youngs, l1_distance(qf::vof::youngs_normal(c), exact));
    ++lines;
  }
  std::printf("%d lines, |slope| <= 1/2: normal error mixed %.2e, centred %.2e, youngs %.2e\n", lines,
              worst_mixed, worst_centred, worst_youngs);
  // measured 4.4e-16 for both (5.0e-16 over 200000 lines): sums of three fractions and one
  // division
  EXPECT_LT(worst_mixed, 4e-15);
  EXPECT_LT(worst_centred, 4e-15);
  // Youngs is not exact for lines (measured 8.8e-2): why the mixed scheme
  EXPECT_GT(worst_youngs, 1e-2);
}

TEST(VofNormal, UniformBlockGivesDefault) {
  Block3 full{};
  for (auto& row : full) row.fill(1.0);
  for (const Vec2 m :
       {qf::vof::youngs_normal(full), qf::vof::centred_normal(full), qf::vof::mixed_normal(full)}) {
    EXPECT_EQ(m.x, 0.0);
    EXPECT_EQ(m.y, 1.0);
  }
  Block3 drop{}; // a drop under the resolution in the middle cell: symmetric, no gradient
  drop[1][1] = 0.3;
  const Vec2 m = qf::vof::mixed_normal(drop);
  EXPECT_EQ(std::abs(m.x) + std::abs(m.y), 1.0);
}

/// The area of the disk of radius r about 0 in [x0, x1] x [y0, y1]: the integral in x of the
/// chord's part in [y0, y1], in closed form on the pieces between the points where the
/// circle crosses y0 or y1 (antiderivative of sqrt(r^2 - x^2)).
double disk_area(double r, double x0, double x1, double y0, double y1) {
  const auto half_chord = [&](double u) { return std::sqrt(std::max(0.0, r * r - u * u)); };
  const auto primitive = [&](double u) {
    return 0.5 * (u * half_chord(u) + r * r * std::asin(std::clamp(u / r, -1.0, 1.0)));
  };
  const double lo = std::max(x0, -r), hi = std::min(x1, r);
  if (!(lo < hi)) return 0.0;
  std::vector<double> breaks = {lo, hi};
  for (const double y : {y0, y1})
    if (std::abs(y) < r)
      for (const double u : {-half_chord(y), half_chord(y)})
        if (u > lo && u < hi) breaks.push_back(u);
  std::sort(breaks.begin(), breaks.end());
  double total = 0.0;
  for (std::size_t k = 0; k + 1 < breaks.size(); ++k) {
    const double a = breaks[k], b = breaks[k + 1], s = half_chord(0.5 * (a + b));
    if (std::min(y1, s) <= std::max(y0, -s)) continue;
    const double arc = primitive(b) - primitive(a);
    total += (y1 < s ? y1 * (b - a) : arc) - (y0 > -s ? y0 * (b - a) : -arc);
  }
  return total;
}

struct CircleErrors {
  double max = 0.0, mean = 0.0;
  double mean_angle = 0.0; ///< of the normal from the radius through the cell's centre
};

/// PLIC of a disk of radius r cells (its centre off the grid): the distance of the end points
/// of each cut cell's segment from the circle, relative to r, for the normal `normal`, and
/// the normal's angle from the radius.
template <class Normal> CircleErrors circle_reconstruction(double r, Normal normal) {
  const double ox = 0.137, oy = -0.291;
  const auto fraction = [&](int i, int j) {
    const double x = i - ox, y = j - oy;
    return disk_area(r, x - 0.5, x + 0.5, y - 0.5, y + 0.5);
  };
  CircleErrors e;
  int cells = 0;
  const int n = static_cast<int>(r) + 2;
  for (int j = -n; j <= n; ++j)
    for (int i = -n; i <= n; ++i) {
      const double x = i - ox, y = j - oy;
      // the cells the circle cuts, decided geometrically (the fractions of inner cells are 1
      // to round-off only)
      const double nearest = std::hypot(std::max(0.0, std::abs(x) - 0.5), std::max(0.0, std::abs(y) - 0.5));
      if (!(nearest < r && std::hypot(std::abs(x) + 0.5, std::abs(y) + 0.5) > r)) continue;
      Block3 c{};
      for (int q = 0; q < 3; ++q)
        for (int p = 0; p < 3; ++p) c[q][p] = fraction(i + p - 1, j + q - 1);
      const Vec2 m = normal(c);
      e.mean_angle += std::abs(std::atan2(m.x * y - m.y * x, m.x * x + m.y * y));
      const auto seg = qf::vof::interface_segment(m, qf::vof::line_alpha(c[1][1], m));
      if (!seg) continue;
      for (const Vec2 p : {seg->from, seg->to}) {
        const double d = std::abs(std::hypot(x + p.x, y + p.y) - r) / r;
        e.max = std::max(e.max, d);
        e.mean += d;
      }
      ++cells;
    }
  e.mean /= 2 * cells;
  e.mean_angle /= cells;
  return e;
}

TEST(VofNormal, CircleReconstructionConverges) {
  // Youngs' normal does not converge (it is not exact for lines: its mean angle from the
  // radius stays at 0.019 rad from 16 to 128 cells), but the reconstruction is first order:
  // its segments are O(h) from the circle, the angle error times the segment's length. The
  // mixed normal is exact where the circle is within a slope of 1/2 of the grid axes, so its
  // mean distance is second order; its max, near the diagonals where Youngs takes over, tends
  // to first order.
  // Measured, r = 16, 32, 64, 128 cells: Youngs max 1.44e-3, 6.58e-4, 2.99e-4, 1.44e-4
  // (orders 1.13, 1.14, 1.06); mixed mean 2.9e-4, 7.3e-5, 1.9e-5, 5.4e-6 (orders 2.00, 1.92,
  // 1.83), mixed max 7.7e-4, 1.7e-4, 6.4e-5, 2.9e-5. Bounds 0.9 and 1.6 leave 0.15 to 0.2
  // of margin below the lowest order measured.
  CircleErrors youngs_before, mixed_before;
  for (const double r : {16.0, 32.0, 64.0, 128.0}) {
    const auto youngs = circle_reconstruction(r, qf::vof::youngs_normal);
    const auto mixed = circle_reconstruction(r, qf::vof::mixed_normal);
    std::printf(
        "r = %3.0f cells: youngs max %.3e (mean angle %.4f), mixed mean %.3e, max %.3e (mean angle %.4f)\n",
        r, youngs.max, youngs.mean_angle, mixed.mean, mixed.max, mixed.mean_angle);
    if (r > 16.0) {
      const double youngs_order = std::log2(youngs_before.max / youngs.max);
      const double mixed_order = std::log2(mixed_before.mean / mixed.mean);
      std::printf("  orders: youngs max %.2f, mixed mean %.2f\n", youngs_order, mixed_order);
      EXPECT_GT(youngs_order, 0.9);
      EXPECT_GT(mixed_order, 1.6);
    }
    youngs_before = youngs;
    mixed_before = mixed;
  }
}

TEST(VofSegment, KnownLines) {
  struct Case {
    Vec2 m;
    double alpha;
    Vec2 from, to;
  };
  // the fluid on the left going from -> to
  const Case cases[] = {
      {{1, 1}, 0.0, {0.5, -0.5}, {-0.5, 0.5}},     {{0, 1}, 0.25, {0.5, 0.25}, {-0.5, 0.25}},
      {{1, 0}, -0.3, {-0.3, -0.5}, {-0.3, 0.5}},   {{-1, 2}, 0.1, {0.5, 0.3}, {-0.5, -0.2}},
      {{3, 1}, 1.6, {0.5, 0.1}, {1.1 / 3.0, 0.5}}, {{-2, -1e-300}, 0.5, {-0.25, 0.5}, {-0.25, -0.5}},
      {{0, 1}, 0.5, {0.5, 0.5}, {-0.5, 0.5}}, // on the top edge
      {{1, 1}, 1.0, {0.5, 0.5}, {0.5, 0.5}},  // through a corner only
  };
  for (const auto& k : cases) {
    const auto seg = qf::vof::interface_segment(k.m, k.alpha);
    ASSERT_TRUE(seg.has_value());
    EXPECT_NEAR(seg->from.x, k.from.x, 1e-16);
    EXPECT_NEAR(seg->from.y, k.from.y, 1e-16);
    EXPECT_NEAR(seg->to.x, k.to.x, 1e-16);
    EXPECT_NEAR(seg->to.y, k.to.y, 1e-16);
    EXPECT_NEAR(qf::vof::interface_length(k.m, k.alpha), std::hypot(k.to.x - k.from.x, k.to.y - k.from.y),
                2e-16);
  }
  EXPECT_DOUBLE_EQ(qf::vof::interface_length({1, 1}, 0.0), std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(qf::vof::interface_length({-1, 2}, 0.1), std::sqrt(1.25));
  EXPECT_FALSE(qf::vof::interface_segment({1, 1}, 1.01).has_value());
  EXPECT_FALSE(qf::vof::interface_segment({0, 0}, 0.0).has_value());
  EXPECT_FALSE(qf::vof::interface_segment({1, 1}, std::nan("")).has_value());
  EXPECT_EQ(qf::vof::interface_length({1, -1}, -1.5), 0.0);
}

TEST(VofSegment, RandomLinesAgreeWithClipping) {
  // the end points on the boundary and on the line, the fluid on their left, and the length
  // the distance between the two points where the clipping crosses the line
  std::mt19937_64 rng(5);
  const auto ms = test_normals(rng, 20000);
  std::uniform_real_distribution<double> offset(-0.49, 0.49);
  double worst_line = 0.0, worst_length = 0.0;
  for (const Vec2 m : ms) {
    const double scale = std::abs(m.x) + std::abs(m.y);
    const double alpha = offset(rng) * scale;
    const auto seg = qf::vof::interface_segment(m, alpha);
    ASSERT_TRUE(seg.has_value());
    for (const Vec2 p : {seg->from, seg->to}) {
      EXPECT_EQ(std::max(std::abs(p.x), std::abs(p.y)), 0.5);
      worst_line = std::max(worst_line, std::abs(m.x * p.x + m.y * p.y - alpha) / scale);
    }
    const Polygon fluid = clip_below(unit_cell, m, alpha);
    Polygon on_line;
    for (const Vec2 p : fluid)
      if (std::abs(m.x * p.x + m.y * p.y - alpha) <= 1e-14 * scale) on_line.push_back(p);
    if (on_line.size() == 2) {
      const double length = std::hypot(on_line[1].x - on_line[0].x, on_line[1].y - on_line[0].y);
      const double dl = std::abs(qf::vof::interface_length(m, alpha) - length);
      worst_length = std::max(worst_length, dl);
    }
    Vec2 centroid{0, 0};
    for (const Vec2 p : fluid) centroid = {centroid.x + p.x / fluid.size(), centroid.y + p.y / fluid.size()};
    const Vec2 along{seg->to.x - seg->from.x, seg->to.y - seg->from.y};
    EXPECT_GT(along.x * (centroid.y - seg->from.y) - along.y * (centroid.x - seg->from.x), 0.0);
  }
  std::printf("segments: max distance from the line %.2e, length difference %.2e\n", worst_line,
              worst_length);
  // measured 1.3e-16 and 1.3e-15; against exact rational arithmetic the worst of these
  // lengths is off by 1.0e-15 here and by 1.0e-15 in the clipping: a few ulp each, from the
  // subtraction alpha - m_x x at an end point
  EXPECT_LT(worst_line, 1e-15);
  EXPECT_LT(worst_length, 4e-15);
}

} // namespace
