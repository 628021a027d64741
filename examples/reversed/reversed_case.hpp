// The reversed vortex: Popinet's `reversed` case of Gerris and Basilisk (Basilisk's
// src/test/reversed.c), after Rider & Kothe (1998, J. Comput. Phys. 141, 112) and LeVeque
// (1996, SIAM J. Numer. Anal. 33, 627). A disk of fluid, radius 0.2 centred at
// (-0.2, -0.236338) in the closed box [-0.5, 0.5]^2, is carried by the divergence-free
// velocity of the streamfunction
//
//   psi(x, y, t) = -1.5 sin(2 pi t / T) sin(pi (x + 1/2)) sin(pi (y + 1/2)) / pi,  T = 15,
//
// u = -d psi / dy, v = d psi / dx: a single vortex that winds the disk into a thin spiral
// filament until t = T / 2, then reverses and unwinds it, so that at t = T the exact
// solution is the initial disk again. The L1 error sum |c - c0| h^2 at t = T measures what
// the advection lost on the way (the filament thins below the grid spacing); the volume of
// fluid is conserved to round-off. Published L1 (Popinet 2009, J. Comput. Phys. 228, 5838,
// and Basilisk's reversed.c): 5.73e-2, 9.88e-3, 1.22e-3 on 32^2, 64^2, 128^2 uniform grids,
// 5.56e-2, 1.10e-2, 1.83e-3 adapted.
//
// Here: qf::vof::PlicAdvection (split PLIC, Weymouth-Yue correction) on a uniform tree or
// adapted every step by the wavelet criterion on c (adapt_wavelet, levels min to max, blocks
// of 4 x 4 cells, or 2 x 2: the cell tree, the fewest leaves, at twice the cost per leaf of
// 4 x 4); the disk set and measured as
// Basilisk's reversed.c sets it (the levelset R^2 - r^2 at the cell corners); the velocity
// at each step's midpoint, Courant number 1/2, the steps spread evenly over the time left
// to T. The case test_vof and bench_vof run.
#pragma once

#include <quadflow/adapt/wavelet.hpp>
#include <quadflow/solvers/finite_volume.hpp>
#include <quadflow/tree/tree.hpp>
#include <quadflow/vof/geometry.hpp>
#include <quadflow/vof/vof.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <vector>

namespace reversed {

constexpr double pi = M_PI;
constexpr double T = 15.0; ///< the period: the flow reverses at T / 2, the disk is back at T

/// The fraction of the square cell of centre (x, y) and side h inside the circle of centre
/// (X, Y) and radius R: cells cut by the circle are split `depth` times, and the smallest
/// pieces take the area under the circle's tangent (error ~ (h / 2^depth)^3 / R per piece).
inline double circle_fraction(double x, double y, double h, double X, double Y, double R, int depth = 6) {
  const double d = std::hypot(x - X, y - Y);
  if (d + 0.7072 * h < R) return 1.0;
  if (d - 0.7072 * h > R) return 0.0;
  if (depth == 0 || d == 0.0) return qf::vof::area({(x - X) / d, (y - Y) / d}, (R - d) / h);
  double s = 0.0;
  for (int q = 0; q < 4; ++q)
    s += circle_fraction(x + (q % 2 - 0.5) * 0.5 * h, y + (q / 2 - 0.5) * 0.5 * h, 0.5 * h, X, Y, R,
                         depth - 1);
  return 0.25 * s;
}

struct Circle {
  double X, Y, R;
};

/// The disk at t = 0 and t = T.
constexpr Circle circle{-0.2, -0.236338, 0.2};

/// c on the leaves: the circle's fractions; the periodic images too if `period` > 0
inline void set_circle(qf::Tree& t, qf::Scalar c, Circle k, double period = 0.0) {
  const int B = t.block_size();
  for (const auto b : t.leaves())
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) {
        double f = 0.0;
        const int n = period > 0.0 ? 1 : 0;
        for (int a = -n; a <= n; ++a)
          for (int e = -n; e <= n; ++e)
            f += circle_fraction(t.x(b, i), t.y(b, j), t.h(b), k.X + a * period, k.Y + e * period, k.R);
        t.at(c, b, i, j) = std::min(f, 1.0);
      }
}

/// c on the leaves from the levelset phi(x, y) (fluid where phi > 0) at the cells' corners
/// (qf::vof::corner_fraction, Basilisk's fractions()).
template <class Phi> void set_levelset(qf::Tree& t, qf::Scalar c, const Phi& phi) {
  const int B = t.block_size();
  for (const auto b : t.leaves()) {
    const double h = t.h(b);
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) {
        const double x0 = t.x(b, i) - 0.5 * h, y0 = t.y(b, j) - 0.5 * h;
        t.at(c, b, i, j) =
            qf::vof::corner_fraction(phi(x0, y0), phi(x0 + h, y0), phi(x0, y0 + h), phi(x0 + h, y0 + h));
      }
  }
}

/// The disk as Basilisk's reversed.c sets it: the levelset R^2 - |x - X|^2 at the corners.
inline void set_disk(qf::Tree& t, qf::Scalar c, Circle k) {
  set_levelset(
      t, c, [k](double x, double y) { return k.R * k.R - ((x - k.X) * (x - k.X) + (y - k.Y) * (y - k.Y)); });
}

/// A copy of the leaves' values of c.
inline std::vector<double> leaf_values(const qf::Tree& t, qf::Scalar c) {
  const int B = t.block_size();
  std::vector<double> v;
  for (const auto b : t.leaves())
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) v.push_back(t.at(c, b, i, j));
  return v;
}

struct Shape {
  double l1 = 0.0; ///< sum |c - c0| h^2
  double lo = 1.0; ///< min c
  double hi = 0.0; ///< max c
};

/// c on the leaves against c0 (leaf_values of the same tree).
inline Shape compare(const qf::Tree& t, qf::Scalar c, const std::vector<double>& c0) {
  const int B = t.block_size();
  Shape s;
  std::size_t n = 0;
  for (const auto b : t.leaves()) {
    const double h2 = t.h(b) * t.h(b);
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) {
        const double v = t.at(c, b, i, j);
        s.l1 += std::abs(v - c0[n++]) * h2;
        s.lo = std::min(s.lo, v);
        s.hi = std::max(s.hi, v);
      }
  }
  return s;
}

/// Face velocities from a streamfunction, u = -d psi / dy, v = d psi / dx (Basilisk's
/// orientation), each face's as the difference of psi at its ends over h: the discrete
/// divergence of every leaf cell is zero to round-off, across resolution jumps too.
template <class Psi> void from_streamfunction(qf::Tree& t, qf::FaceVector uf, const Psi& psi) {
  const int B = t.block_size();
  for (const auto b : t.leaves()) {
    const double h = t.h(b);
    for (int j = 0; j < B; ++j)
      for (int i = 0; i <= B; ++i) {
        const double x = t.x(b, i) - 0.5 * h, y = t.y(b, j);
        t.face_x(uf, b)[i + j * (B + 1)] = -(psi(x, y + 0.5 * h) - psi(x, y - 0.5 * h)) / h;
      }
    for (int j = 0; j <= B; ++j)
      for (int i = 0; i < B; ++i) {
        const double x = t.x(b, i), y = t.y(b, j) - 0.5 * h;
        t.face_y(uf, b)[i + j * B] = (psi(x + 0.5 * h, y) - psi(x - 0.5 * h, y)) / h;
      }
  }
  t.sync_faces(uf);
}

/// to = s * from, face by face.
inline void scale_faces(qf::Tree& t, qf::FaceVector to, qf::FaceVector from, double s) {
  const auto& a = t.data(from);
  auto& r = t.data(to);
  for (std::size_t k = 0; k < a.size(); ++k) r[k] = s * a[k];
  t.sync_faces(to);
}

/// The time-independent part of psi.
inline double psi0(double x, double y) {
  return -1.5 * std::sin(pi * (x + 0.5)) * std::sin(pi * (y + 0.5)) / pi;
}

/// from_streamfunction(t, uf, psi0), the same bits, with the sines of psi0 taken once per
/// block row and column instead of four times per face: the adaptive runs rebuild the
/// velocity after every adaptation, and the sines were most of that.
inline void from_psi0(qf::Tree& t, qf::FaceVector uf) {
  const int B = t.block_size();
  // per block: sines at the x of the x-faces (= the west sides of the cells, also the y-faces'
  // west ends), at the east sides, and likewise in y; the same expressions of the
  // coordinates as from_streamfunction's calls of psi0 make
  std::vector<double> xw(B + 1), xe(B), ys(B + 1), yn(B);
  const auto s = [](double z) { return std::sin(pi * (z + 0.5)); };
  for (const auto b : t.leaves()) {
    const double h = t.h(b);
    for (int i = 0; i <= B; ++i) xw[i] = s(t.x(b, i) - 0.5 * h);
    for (int i = 0; i < B; ++i) xe[i] = s(t.x(b, i) + 0.5 * h);
    for (int j = 0; j <= B; ++j) ys[j] = s(t.y(b, j) - 0.5 * h);
    for (int j = 0; j < B; ++j) yn[j] = s(t.y(b, j) + 0.5 * h);
    const auto psi = [](double sx, double sy) { return -1.5 * sx * sy / pi; };
    double* fx = t.face_x(uf, b);
    double* fy = t.face_y(uf, b);
    for (int j = 0; j < B; ++j)
      for (int i = 0; i <= B; ++i) fx[i + j * (B + 1)] = -(psi(xw[i], yn[j]) - psi(xw[i], ys[j])) / h;
    for (int j = 0; j <= B; ++j)
      for (int i = 0; i < B; ++i) fy[i + j * B] = (psi(xe[i], ys[j]) - psi(xw[i], ys[j])) / h;
  }
  t.sync_faces(uf);
}

/// Adaptivity: adapt_wavelet on c before every `every`-th step (every step by default).
struct Adaptive {
  qf::WaveletParams params;
  double tolerance = 5e-3;
  int every = 1; ///< adapt before every `every`-th step
};

struct Result {
  double l1_error = 0.0;     ///< sum |c - c0| h^2 at t = T, on the final tree
  double volume_error = 0.0; ///< |V(T) - V(0)| / V(0)
  double c_min = 1.0, c_max = 0.0;
  double volume0 = 0.0, volume = 0.0;
  double worst_residual = 0.0; ///< largest |budget residual| of a step
  qf::vof::VolumeBudget total; ///< the budget summed over the steps
  std::int64_t steps = 0;
  std::int64_t leaves = 0;     ///< leaf cells at the end
  std::int64_t max_leaves = 0; ///< leaf cells, the most over the steps
  double mean_leaves = 0.0;    ///< leaf cells, the mean over the steps
  double seconds = 0.0;        ///< wall time of the time stepping (adaptation included)
  // with a tracer (stripes of concentration 1 and 0 across the disk, t = phi c)
  double tracer_error = 0.0;  ///< |amount(T) - amount(0)| / amount(0)
  double tracer_excess = 0.0; ///< the largest of t - c and -t (the bounds 0 <= t <= c)
};

/// The stripes a tracer marks: concentration 1 in bands 0.05 wide across y, 0 between.
inline double stripe(double, double y) { return std::fmod(y + 10.0, 0.1) < 0.05 ? 1.0 : 0.0; }

/// The reversed vortex on the tree t, whose leaves cover [-0.5, 0.5]^2 (closed box): as
/// they are if `adaptive` is null, else adapted to the disk first (adapt_wavelet_to) and
/// every step. The L1 error is measured on the final tree against the disk's fractions on
/// it.
inline Result run(qf::Tree& t, double cfl = 0.5, const Adaptive* adaptive = nullptr, bool tracer = false) {
  auto c = t.add_scalar("c", qf::vof::intergrid_fraction());
  auto uf0 = t.add_face_vector("uf0");
  auto uf = t.add_face_vector("uf");
  const std::vector<qf::WaveletField> criterion{{c, adaptive ? adaptive->tolerance : 1.0}};
  if (adaptive)
    qf::adapt_wavelet_to(t, criterion, adaptive->params, [&](qf::Tree&) { set_disk(t, c, circle); });
  else
    set_disk(t, c, circle);
  from_psi0(t, uf0);
  qf::vof::PlicAdvection vof(t, c, uf);
  qf::Scalar stripes{-1};
  if (tracer) {
    stripes = t.add_scalar("stripes");
    const int B = t.block_size();
    for (const auto b : t.leaves())
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i) t.at(stripes, b, i, j) = stripe(t.x(b, i), t.y(b, j)) * t.at(c, b, i, j);
    vof.add_tracer(stripes);
  }
  Result r;
  r.volume0 = vof.volume();
  const double amount0 = tracer ? vof.tracer_amount(0) : 0.0;
  r.max_leaves = t.leaf_cells();
  double leaf_sum = 0.0;
  const auto start = std::chrono::steady_clock::now();
  std::vector<double> scratch;
  double dt_u0 = qf::courant_dt(t, uf0, cfl, scratch); // the Courant step of u0
  double time = 0.0;
  while (time < T) {
    if (adaptive && vof.steps() % adaptive->every == 0) {
      const auto a = qf::adapt_wavelet(t, criterion, adaptive->params);
      if (a.refined + a.coarsened > 0) {
        from_psi0(t, uf0);
        dt_u0 = qf::courant_dt(t, uf0, cfl, scratch);
        r.max_leaves = std::max(r.max_leaves, t.leaf_cells());
      }
    }
    leaf_sum += static_cast<double>(t.leaf_cells());
    // The velocity at the step's midpoint, dt for Courant number cfl there and at the
    // step's start (capped at 0.1, Basilisk's DT, while the flow is slow), spread evenly
    // over the steps left to T. The velocity is u0(x) sin(2 pi t / T), so the discrete
    // motion is u0's flow over the pseudo-time sum of sin(2 pi t_k) dt_k, which must come
    // back to zero at T: with the midpoint value its error is O(dt^2). With the value at the
    // step's start (Basilisk's reversed.c) it is O(dt) unless the steps land on every
    // quarter period, where the symmetry cancels it: spread over the whole period, Courant
    // steps then leave a pseudo-time of 2.5e-3 at 256^2, a displacement of a cell.
    double dt = 0.0;
    for (double f = std::abs(std::sin(2.0 * pi * time / T)), k = 0; k < 3; ++k) {
      const double dt_max = std::min(f > 0.0 ? dt_u0 / f : 0.1, 0.1);
      dt = (T - time) / std::ceil((T - time) / dt_max * (1 - 1e-12));
      f = std::max(f, std::abs(std::sin(2.0 * pi * (time + 0.5 * dt) / T)));
    }
    scale_faces(t, uf, uf0, std::sin(2.0 * pi * (time + 0.5 * dt) / T));
    const auto b = vof.step(dt);
    r.worst_residual = std::max(r.worst_residual, std::abs(b.residual()));
    time = std::abs(time + dt - T) < 1e-12 ? T : time + dt;
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.volume = vof.volume();
  r.volume_error = std::abs(r.volume - r.volume0) / r.volume0;
  if (tracer) {
    r.tracer_error = std::abs(vof.tracer_amount(0) - amount0) / amount0;
    const int B = t.block_size();
    for (const auto b : t.leaves())
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i) {
          const double v = t.at(stripes, b, i, j), f = t.at(c, b, i, j);
          r.tracer_excess = std::max({r.tracer_excess, v - f, -v});
        }
  }
  r.total = vof.total();
  r.steps = vof.steps();
  r.leaves = t.leaf_cells();
  r.mean_leaves = r.steps > 0 ? leaf_sum / static_cast<double>(r.steps) : static_cast<double>(r.leaves);
  auto exact = t.add_scalar("c_exact");
  set_disk(t, exact, circle);
  const Shape s = compare(t, c, leaf_values(t, exact));
  r.l1_error = s.l1;
  r.c_min = s.lo;
  r.c_max = s.hi;
  return r;
}

/// The box [-0.5, 0.5]^2, closed.
inline qf::Domain box() { return qf::Domain{-0.5, -0.5, 1.0, 1, 1, false, false}; }

/// 2^level x 2^level cells.
inline Result uniform(int level, double cfl = 0.5) {
  qf::Tree t(box(), {8, level});
  for (;;) {
    const auto st = t.adapt_cells([&](std::int32_t b, int, int) {
      return t.level(b) < level ? qf::Decision::refine : qf::Decision::keep;
    });
    if (st.refined == 0) break;
  }
  return run(t, cfl);
}

/// Adapted by the wavelet criterion on c, levels min_level to max_level, from the root, on
/// blocks of block_size x block_size cells.
inline Result wavelet(int max_level, double tolerance, int min_level, double cfl = 0.5, int every = 1,
                      int block_size = 4) {
  qf::Tree t(box(), {block_size, max_level});
  Adaptive a;
  a.tolerance = tolerance;
  a.every = every;
  a.params.min_level = min_level;
  a.params.max_level = max_level;
  return run(t, cfl, &a);
}

} // namespace reversed
