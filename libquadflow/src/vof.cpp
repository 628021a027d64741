// Split PLIC volume-of-fluid advection on the tree; the scheme and its choices are in
// vof/vof.hpp.
#include "quadflow/vof/vof.hpp"

#include "quadflow/solvers/finite_volume.hpp"
#include "quadflow/tree/iterate.hpp"
#include "quadflow/vof/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace qf::vof {

namespace {

/// Round-off excursions out of [0, 1] that are clamped; larger ones are reported.
constexpr double roundoff = 1e-12;

/// The 3 x 3 block of fractions around a[0] (row stride P).
inline Block3 gather(const double* a, std::ptrdiff_t P) {
  Block3 blk;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) blk[j][i] = a[(i - 1) + (j - 1) * P];
  return blk;
}

/// The fraction of the rectangle that a face's velocity sweeps out of the upwind cell at a
/// (its 3 x 3 ring readable), in direction d, with Courant number s = |u_n| dt / h, out
/// through the upwind cell's right side if forward, else its left side.
inline double swept_fraction(const double* a, std::ptrdiff_t P, int d, bool forward, double s) {
  const double cu = a[0];
  if (cu <= 0.0 || cu >= 1.0) return cu;
  const Vec2 m = mixed_normal(gather(a, P));
  const double alpha = line_alpha(cu, m);
  const double lo = forward ? 0.5 - s : -0.5, hi = forward ? 0.5 : -0.5 + s;
  return d == 0 ? rectangle_fraction(m, alpha, {lo, -0.5}, {hi, 0.5})
                : rectangle_fraction(m, alpha, {-0.5, lo}, {0.5, hi});
}

} // namespace

double prolong_fraction(const double* c, std::ptrdiff_t stride, int sx, int sy) {
  const double f = c[0];
  if (f <= 0.0 || f >= 1.0) return f;
  const Vec2 m = mixed_normal(gather(c, stride));
  const double alpha = line_alpha(f, m);
  // the quadrant [0, sx/2] x [0, sy/2] of the parent's frame (corners in either order)
  return rectangle_fraction(m, alpha, {0.0, 0.0}, {0.5 * sx, 0.5 * sy});
}

InterGrid intergrid_fraction() { return {"vof", restrict_average, prolong_fraction}; }

void VolumeBudget::add(const VolumeBudget& o) {
  change += o.change;
  boundary += o.boundary;
  divergence += o.divergence;
  clamped += o.clamped;
  worst_excess = std::max(worst_excess, o.worst_excess);
}

PlicAdvection::PlicAdvection(Tree& tree, Scalar c, FaceVector uf) : t_(tree), c_(c), uf_(uf) {
  if (c.id < 0) throw std::invalid_argument("PlicAdvection: the fraction is required");
  if (uf.id < 0) throw std::invalid_argument("PlicAdvection: the face velocity is required");
  t_.set_intergrid(c_, intergrid_fraction());
  cc_ = t_.add_scalar(t_.unused_name(t_.name(c) + ".vof_indicator"), intergrid_injection());
  flux_ = t_.add_face_vector(t_.unused_name(t_.name(c) + ".vof_flux"));
}

VolumeBudget PlicAdvection::step(double dt) {
  const int B = t_.block_size();
  const auto P = t_.stride();
  for_each_leaf(t_, [&](std::int32_t b) {
    const double* a = t_.cells(c_, b);
    double* ind = t_.cells(cc_, b);
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) ind[i + j * P] = a[i + j * P] > 0.5 ? 1.0 : 0.0;
  });
  VolumeBudget budget;
  const bool x_first = steps_ % 2 == 0;
  sweep(x_first ? 0 : 1, dt, budget);
  sweep(x_first ? 1 : 0, dt, budget);
  ++steps_;
  total_.add(budget);
  return budget;
}

void PlicAdvection::sweep(int d, double dt, VolumeBudget& budget) {
  const int B = t_.block_size();
  const auto P = t_.stride();
  t_.fill_ghosts(c_, Halo{2, true});

  // 1. the fluxes through the faces of direction d, each by its owner
  for_each_leaf(t_, [&](std::int32_t b) {
    const auto o = t_.owned_faces(b);
    const double* a = t_.cells(c_, b);
    const double k = dt / t_.h(b);
    if (d == 0) {
      const double* ux = t_.face_x(uf_, b);
      double* fx = t_.face_x(flux_, b);
      for (int j = 0; j < B; ++j)
        for (int i = o.xbegin; i < o.xend; ++i) {
          const int f = i + j * (B + 1);
          const double un = ux[f];
          const bool forward = un > 0.0;
          const double* up = a + (forward ? i - 1 : i) + j * P;
          fx[f] = un == 0.0 ? 0.0 : un * swept_fraction(up, P, 0, forward, std::abs(un) * k);
        }
    } else {
      const double* uy = t_.face_y(uf_, b);
      double* fy = t_.face_y(flux_, b);
      for (int j = o.ybegin; j < o.yend; ++j)
        for (int i = 0; i < B; ++i) {
          const int f = i + j * B;
          const double un = uy[f];
          const bool forward = un > 0.0;
          const double* up = a + i + (forward ? j - 1 : j) * P;
          fy[f] = un == 0.0 ? 0.0 : un * swept_fraction(up, P, 1, forward, std::abs(un) * k);
        }
    }
  });
  t_.sync_faces(flux_);

  // 2. the update, and each leaf's share of the budget
  const auto& topo = t_.topology();
  const bool periodic = d == 0 ? t_.domain().periodic_x : t_.domain().periodic_y;
  const auto leaves = t_.leaves();
  const auto n = static_cast<std::int64_t>(leaves.size());
  slots_.assign(static_cast<std::size_t>(n), VolumeBudget{});
#pragma omp parallel for schedule(static) if (n > 16)
  for (std::int64_t q = 0; q < n; ++q) {
    const std::int32_t b = leaves[q];
    VolumeBudget s;
    double* a = t_.cells(c_, b);
    const double* ind = t_.cells(cc_, b);
    const double h = t_.h(b), h2 = h * h, k = dt / h;
    // faces of cell (i, j) in direction d: left at fl, right at fl + next
    const double* F = d == 0 ? t_.face_x(flux_, b) : t_.face_y(flux_, b);
    const double* U = d == 0 ? t_.face_x(uf_, b) : t_.face_y(uf_, b);
    const int row = d == 0 ? B + 1 : B; // face index stride between rows
    const int next = d == 0 ? 1 : B;    // from the left face to the right face
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) {
        const int c = i + j * static_cast<int>(P);
        const int fl = i + j * row;
        const double old = a[c];
        const double corr = ind[c] * k * (U[fl + next] - U[fl]);
        double v = old - k * (F[fl + next] - F[fl]) + corr;
        s.divergence += corr * h2;
        const double excess = std::max({-v, v - 1.0, 0.0});
        if (excess > s.worst_excess || std::isnan(excess)) s.worst_excess = excess;
        if (excess > 0.0 && excess < roundoff) {
          const double clamped = std::clamp(v, 0.0, 1.0);
          s.clamped += (clamped - v) * h2;
          v = clamped;
        }
        s.change += (v - old) * h2;
        a[c] = v;
      }
    if (!periodic) {
      const auto& key = topo.key(b);
      const bool low = key.x[d] == 0, high = key.x[d] + 1 == topo.extent(key.level, d);
      for (int t = 0; t < B; ++t) {
        // face 0 and face B of line t across direction d
        const int f0 = d == 0 ? t * (B + 1) : t;
        const int fB = d == 0 ? B + t * (B + 1) : t + B * B;
        if (low) s.boundary -= dt * h * F[f0];
        if (high) s.boundary += dt * h * F[fB];
      }
    }
    slots_[q] = s;
  }
  for (const auto& s : slots_) budget.add(s);
}

double PlicAdvection::max_dt(double cfl) const { return courant_dt(t_, uf_, cfl, scratch_); }

double PlicAdvection::volume() const { return integral(t_, c_, scratch_); }

} // namespace qf::vof
