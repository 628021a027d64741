// The finite-volume residual shared by the solvers: from flux densities on the faces of a
// leaf (synchronised, so a coarse face holds the mean of the fine ones on it),
//     r = b - div(F) - lambda a,    div(F) = (F_e - F_w + F_n - F_s) / h
// on one leaf block; b and lambda may be absent (id -1: zero). And the advective time-step
// limit of a face velocity, shared by the advection schemes.
#pragma once

#include "quadflow/tree/block_side.hpp"
#include "quadflow/tree/iterate.hpp"
#include "quadflow/tree/tree.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace qf {

namespace detail {
/// The residual's loop over one block; BT > 0 the block side known at compile time (the
/// default layout's 8, the loop unrolled), 0 at run time.
template <int BT>
inline double divergence_residual_block(const double* u, const double* f, const double* lam, const double* fx,
                                        const double* fy, double* r, double inv_h, int B_rt,
                                        std::ptrdiff_t P_rt) {
  const int B = block_side<BT>(B_rt);
  const std::ptrdiff_t P = block_stride<BT>(P_rt);
  double worst = 0.0;
  for (int j = 0; j < B; ++j)
    for (int i = 0; i < B; ++i) {
      const auto c = i + j * P;
      const double div =
          (fx[i + 1 + j * (B + 1)] - fx[i + j * (B + 1)] + fy[i + (j + 1) * B] - fy[i + j * B]) * inv_h;
      r[c] = (f ? f[c] : 0.0) - div - (lam ? lam[c] * u[c] : 0.0);
      const double m = std::abs(r[c]);
      worst = (m > worst || std::isnan(m)) ? m : worst;
    }
  return worst;
}
} // namespace detail

/// Writes the residual of block b into `out`; returns its max norm over the block (NaN
/// propagates).
inline double divergence_residual(Tree& t, std::int32_t b, FaceVector flux, Scalar a, Scalar rhs,
                                  Scalar lambda, Scalar out) {
  const int B = t.block_size();
  const auto P = t.stride();
  const double* u = t.cells(a, b);
  const double* f = rhs.id >= 0 ? t.cells(rhs, b) : nullptr;
  const double* lam = lambda.id >= 0 ? t.cells(lambda, b) : nullptr;
  const double* fx = t.face_x(flux, b);
  const double* fy = t.face_y(flux, b);
  double* r = t.cells(out, b);
  const double inv_h = 1.0 / t.h(b);
  return with_block_side(B, [&](auto side) {
    return detail::divergence_residual_block<decltype(side)::value>(u, f, lam, fx, fy, r, inv_h, B, P);
  });
}

/// courant / max over the leaves' faces of |u_n| / h: the step at that Courant number
/// (infinite for a fluid at rest). scratch: the per-block partials.
inline double courant_dt(const Tree& t, FaceVector uf, double courant, std::vector<double>& scratch) {
  const int B = t.block_size();
  const double fastest = max_over_leaves(t, scratch, [&](std::int32_t b) {
    const double* ux = t.face_x(uf, b);
    const double* uy = t.face_y(uf, b);
    double m = 0.0;
    for (int f = 0; f < (B + 1) * B; ++f) m = std::max({m, std::abs(ux[f]), std::abs(uy[f])});
    return m / t.h(b);
  });
  return fastest > 0.0 ? courant / fastest : std::numeric_limits<double>::infinity();
}

} // namespace qf
